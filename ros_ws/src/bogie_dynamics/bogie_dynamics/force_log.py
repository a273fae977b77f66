"""Measured suspension forces from logs, as blocks (ROS-free): CSV files and MCAP files with
``bogie_msgs/msg/ForceBlock`` messages (written by this system's recorder or any rosbag2 MCAP).

CSV layout: a header row ``time [s],primary_front_left [kN],...`` (a time column first, then one
column per channel, the unit in brackets), then one row per sample at a constant rate. Accepted
units: time s, ms; force N, kN, MN. Rejected with the file and line named: missing or unknown
units, non-numeric or non-finite values, non-increasing time, gaps (a step differing from the
first step by more than ``gap_tolerance`` of it) and unknown channel names.

Both readers stream: memory is one block (and, for CSV, one chunk of CSV_CHUNK_ROWS rows,
parsed at once by numpy's C reader), whatever the file size. MCAP files and bag folders are
read by the project's one tolerant reader, ``bogie_recording.bag_reader``. Blocks from MCAP keep
their recorded stream identity (source name, run id, sequence; bogie_common.stream_integrity),
so a replay is judged by the same rules as the live run.
"""
from __future__ import annotations

import csv
import dataclasses
import itertools
import math
import warnings
from pathlib import Path
from typing import Iterator, Mapping, Sequence

import numpy as np

from .errors import ForceLogError

FORCE_CHANNELS = ("primary_front_left", "primary_rear_left", "secondary_left",
                  "primary_front_right", "primary_rear_right", "secondary_right")
CONTACT_CHANNELS = ("contact_w1", "contact_w2", "contact_w3", "contact_w4")
#: Resolution of the published wheel-rail contact forces [N]: bogie_msgs/ContactForceBlock
#: carries them as float32 whole newtons (its definition says why that is enough).
CONTACT_RESOLUTION_N = 1.0
TIME_UNITS = {"s": 1.0, "ms": 1e-3}
FORCE_UNITS = {"N": 1.0, "kN": 1e3, "MN": 1e6}
FORCE_TOPIC = "/bogie/forces"
FORCE_BLOCK_TYPE = "bogie_msgs/msg/ForceBlock"


@dataclasses.dataclass(frozen=True)
class ForceBlock:
    """Forces [N] of ``n`` samples (rows) x channels, first sample at ``stamp_s``."""

    stamp_s: float
    sample_period_s: float
    channel_names: tuple[str, ...]
    data_n: np.ndarray
    speed_m_s: float = 0.0
    distance_m: float = 0.0
    frame_id: str = ""
    # Recorded stream identity (MCAP); None / '' for CSV logs and for recordings made before
    # blocks carried a run id.
    source_name: str = ""
    run_id: str = ""
    sequence: int | None = None

    @property
    def n_samples(self) -> int:
        return self.data_n.shape[0]


def contact_samples(data_n: np.ndarray) -> np.ndarray:
    """Contact forces [N] as published: rounded to CONTACT_RESOLUTION_N, as float32 (exact:
    whole newtons up to 2^24 N). Rounding keeps the recording small, the low mantissa bits
    of a float being noise that no compressor shrinks."""
    steps = np.rint(np.asarray(data_n, dtype=np.float64) / CONTACT_RESOLUTION_N)
    return (steps * CONTACT_RESOLUTION_N).astype(np.float32)


def map_channels(names: Sequence[str], mapping: Mapping[str, str] | None, allowed: Sequence[str] | None,
                 where: str) -> tuple[str, ...]:
    """Rename channels by ``mapping`` (source -> target; unmapped names kept) and check them."""
    mapping = mapping or {}
    out = tuple(mapping.get(n, n) for n in names)
    if allowed is not None:
        for source, name in zip(names, out):
            if name not in allowed:
                raise ForceLogError(f"{where}: channel {source!r}: unknown channel name (expected one of "
                                    f"{', '.join(allowed)}; map it with the channel mapping)")
    if len(set(out)) != len(out):
        raise ForceLogError(f"{where}: duplicate channel names after mapping: {', '.join(out)}")
    return out


def _parse_header(cell: str, units: Mapping[str, float], where: str) -> tuple[str, float]:
    name, bracket, rest = cell.strip().partition("[")
    unit = rest.rstrip().rstrip("]").strip()
    if not bracket or not rest.rstrip().endswith("]"):
        raise ForceLogError(f"{where}: column {cell.strip()!r}: missing unit in brackets, e.g. "
                            f"'{name.strip() or 'name'} [{next(iter(units))}]'")
    if unit not in units:
        raise ForceLogError(f"{where}: column {cell.strip()!r}: unknown unit {unit!r} "
                            f"(expected one of {', '.join(units)})")
    return name.strip(), units[unit]


#: Rows of a CSV log parsed at once (numpy's C reader; a Python float() per value cost 7 us per
#: sample, 0.7 ms per block of 100 at 10 kHz, two thirds of the replay node's work per block).
CSV_CHUNK_ROWS = 8192


def _parse_rows_slowly(path: Path, lines: list[str], first_lineno: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    """(values (n, width), line numbers) of CSV ``lines`` row by row with the csv module: blank
    rows skipped, the first bad row raised with the file and line named."""
    rows, linenos = [], []
    for lineno, row in enumerate(csv.reader(lines), start=first_lineno):
        if not row or all(not c.strip() for c in row):
            continue
        if len(row) != width:
            raise ForceLogError(f"{path}:{lineno}: expected {width} values, got {len(row)}")
        try:
            values = [float(c) for c in row]
        except ValueError:
            raise ForceLogError(f"{path}:{lineno}: non-numeric value in {row!r}") from None
        if not all(math.isfinite(v) for v in values):
            raise ForceLogError(f"{path}:{lineno}: NaN or infinite value in {row!r}")
        rows.append(values)
        linenos.append(lineno)
    return np.array(rows, dtype=np.float64).reshape(len(rows), width), np.array(linenos, dtype=np.int64)


def _parse_rows(path: Path, lines: list[str], first_lineno: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    """(values (n, width), line numbers) of CSV ``lines``: numpy's C reader (``np.loadtxt``, which
    rounds a decimal as Python's ``float`` does), or, for a chunk it cannot take whole (blank or
    quoted rows, a bad row: its error is raised), the csv module row by row."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("error")   # "input contained no data": only blank rows
            values = np.loadtxt(lines, delimiter=",", dtype=np.float64, ndmin=2, comments=None)
    except (ValueError, UserWarning):
        values = None
    if values is None or values.shape != (len(lines), width) or not np.isfinite(values).all():  # blank rows skipped
        return _parse_rows_slowly(path, lines, first_lineno, width)
    return values, np.arange(first_lineno, first_lineno + len(lines))


def read_csv_blocks(path: str | Path, block_size: int = 100, channel_map: Mapping[str, str] | None = None,
                    allowed: Sequence[str] | None = FORCE_CHANNELS,
                    gap_tolerance: float = 0.01) -> Iterator[ForceBlock]:
    """Stream a force CSV as blocks of ``block_size`` samples (the last one may be shorter),
    CSV_CHUNK_ROWS rows parsed at once (memory: a chunk and a block, whatever the file size)."""
    path = Path(path)
    if block_size < 1:
        raise ForceLogError(f"block_size: must be >= 1, got {block_size!r}")
    try:
        handle = path.open(newline="")
    except OSError as exc:
        raise ForceLogError(f"{path}: cannot read force log: {exc.strerror}") from None
    with handle:
        header = next(csv.reader([handle.readline()]), None)
        if not header or len(header) < 2:
            raise ForceLogError(f"{path}:1: expected a header 'time [s],<channel> [kN],...'")
        tname, tscale = _parse_header(header[0], TIME_UNITS, f"{path}:1")
        if tname != "time":
            raise ForceLogError(f"{path}:1: first column must be 'time [s]' (or [ms]), got {header[0]!r}")
        cols = [_parse_header(c, FORCE_UNITS, f"{path}:1") for c in header[1:]]
        names = map_channels([c[0] for c in cols], channel_map, allowed, f"{path}:1")
        scales = np.array([c[1] for c in cols])
        pending = np.zeros((0, len(header)))   # parsed rows not yet in a block: time, then forces
        period = last_t = None
        lineno = 2
        while True:
            lines = list(itertools.islice(handle, CSV_CHUNK_ROWS))
            if not lines:
                break
            values, linenos = _parse_rows(path, lines, lineno, len(header))
            lineno += len(lines)
            if not len(values):
                continue
            t = values[:, 0] * tscale
            joined = t if last_t is None else np.concatenate([[last_t], t])
            steps = np.diff(joined)   # steps[k]: from joined[k] to joined[k + 1], on line step_lines[k]
            step_lines = linenos[len(linenos) - len(steps):]
            if period is None and len(steps):
                period = float(steps[0])
            bad = steps <= 0
            if period is not None:
                bad |= np.abs(steps - period) > gap_tolerance * period
            if np.any(bad):   # the first bad step of the chunk, as a row-by-row check finds it
                i = int(np.argmax(bad))
                if steps[i] <= 0:
                    raise ForceLogError(f"{path}:{step_lines[i]}: time {joined[i + 1]:g} s does not increase "
                                        f"(previous {joined[i]:g} s)")
                raise ForceLogError(f"{path}:{step_lines[i]}: gap in time: step {steps[i]:g} s, the log's "
                                    f"sample period is {period:g} s")
            last_t = t[-1]
            values[:, 0] = t
            pending = np.concatenate([pending, values]) if len(pending) else values
            if period is None:
                continue
            whole = len(pending) // block_size * block_size
            for start in range(0, whole, block_size):
                rows = pending[start:start + block_size]
                yield ForceBlock(float(rows[0, 0]), period, names, rows[:, 1:] * scales)
            pending = pending[whole:]
        if period is None:
            raise ForceLogError(f"{path}: need at least two samples to know the sample period")
        if len(pending):
            yield ForceBlock(float(pending[0, 0]), period, names, pending[:, 1:] * scales)


def read_mcap_blocks(path: str | Path, topic: str = FORCE_TOPIC, channel_map: Mapping[str, str] | None = None,
                     allowed: Sequence[str] | None = FORCE_CHANNELS) -> Iterator[ForceBlock]:
    """Stream the ForceBlock messages of ``topic`` from an MCAP file or a rosbag2 bag folder
    (its files in ``metadata.yaml``'s order) with the project's one reader,
    ``bogie_recording.bag_reader`` (the message layout is taken from the file's schema, the
    arrays straight from the CDR payload, so no ROS installation is needed). A file cut
    short is read up to its last complete chunk, with a RuntimeWarning naming it."""
    from bogie_recording.bag_reader import RecordingError, read_messages

    count = 0
    try:
        for recorded in read_messages(str(path), topics=[topic], numpy_arrays=True):
            count += 1
            where = f"{path}: message {count} on {topic}"
            if recorded.type_name != FORCE_BLOCK_TYPE:
                raise ForceLogError(f"{where}: expected {FORCE_BLOCK_TYPE}, got {recorded.type_name or 'no schema'}")
            yield _block_from_message(recorded.message, channel_map, allowed, where)
    except RecordingError as exc:
        raise ForceLogError(str(exc)) from None
    if count == 0:
        raise ForceLogError(f"{path}: no messages on topic {topic!r}")


def _block_from_message(msg, channel_map, allowed, where: str) -> ForceBlock:
    names = map_channels(list(msg.channel_names), channel_map, allowed, where)
    data = np.asarray(msg.data_n, float)
    n = int(msg.n_samples)
    if data.size != n * len(names):
        raise ForceLogError(f"{where}: data_n has {data.size} values, expected n_samples x channels "
                            f"= {n} x {len(names)}")
    if not np.all(np.isfinite(data)):
        raise ForceLogError(f"{where}: NaN or infinite force")
    if not msg.sample_period_s > 0:
        raise ForceLogError(f"{where}: sample_period_s must be > 0, got {msg.sample_period_s}")
    stamp = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
    return ForceBlock(stamp, float(msg.sample_period_s), names, data.reshape(n, len(names)),
                      float(msg.speed_m_s), float(msg.distance_m), msg.header.frame_id,
                      getattr(msg, "source_name", ""), getattr(msg, "run_id", ""), int(msg.sequence))


def read_blocks(path: str | Path, block_size: int = 100, topic: str = FORCE_TOPIC,
                channel_map: Mapping[str, str] | None = None,
                allowed: Sequence[str] | None = FORCE_CHANNELS) -> Iterator[ForceBlock]:
    """CSV (``.csv``) or MCAP (``.mcap``, or a rosbag2 bag folder of them) by file extension."""
    suffix = Path(path).suffix.lower()
    if Path(path).is_dir() or suffix == ".mcap":
        return read_mcap_blocks(path, topic, channel_map, allowed)
    if suffix == ".csv":
        return read_csv_blocks(path, block_size, channel_map, allowed)
    raise ForceLogError(f"{path}: unknown log format {suffix!r} (expected .csv or .mcap)")


def write_csv(path: str | Path, blocks, stamp_decimals: int = 9) -> int:
    """Write blocks (same channels, consecutive) as a CSV that ``read_csv_blocks`` reads back:
    header ``time [s],<channel> [N],...``. Returns the number of rows written."""
    path = Path(path)
    rows = 0
    with path.open("w", newline="") as handle:
        writer = None
        for block in blocks:
            if writer is None:
                writer = csv.writer(handle)
                writer.writerow(["time [s]"] + [f"{name} [N]" for name in block.channel_names])
            t = block.stamp_s + block.sample_period_s * np.arange(block.n_samples)
            for ti, values in zip(t, block.data_n):
                writer.writerow([f"{ti:.{stamp_decimals}f}"] + [f"{v:.6f}" for v in values])
            rows += block.n_samples
    return rows
