"""Benchmark: the bag reader's decoding speed and where its time goes (issue 14, item 4).

Target: bag decoding >= 200 MB/s per core, MB being the bags' file bytes (what a fleet
stores and reads), of ``read_messages(bag, topics=["/bogie/forces"], numpy_arrays=True)``
iterated to the end: every force block decoded to a message with its arrays as numpy views.

Bags: the synthetic fleet's (``--bags`` bags of ``--seconds`` s of the six suspension forces
at 1 kHz in blocks of 100, as ``bench_fleet.py`` writes them: 5 kB messages, ~150 to a
chunk), the same bags with a chunk closed each second as the live recorder closes them
(``chunk_max_age_s`` 1.0: 10 blocks, 51 kB a chunk), a 10 kHz bag in blocks of 1,000 (48 kB
messages, as the demo's dynamics node publishes them) and, when it is there, the demo's own
recording ``--demo-bag`` (every topic interleaved in its chunks: forces, contact forces,
fatigue states, diagnostics).

For each, the CPU time (``time.process_time``: one thread, so per core; less sensitive than
the wall clock to other processes on a shared machine), best of ``--repeat``, of:

* reading the files alone, decompressing the chunks alone (zstd, into a reused buffer as the
  reader does), their CRC-32 alone (ISA-L's, which the reader uses, and zlib's);
* the walk over the records (``iter_raw_records``: framing, decompression, CRC);
* ``read_messages`` as shipped (a chunk's messages of one channel and size decoded at once,
  ``bogie_recording.cdr_batch``) and message by message (the batch turned off: the
  generated per-message decoder of ``bogie_recording.cdr``);
* the peers: the ``mcap`` package's reader (records only, no decoding) and mcap-ros2-support
  (``read_messages`` without ``numpy_arrays``: fields as Python values), one pass;
* the reader as it was at ``--before`` (default d51b758, read from git with ``git archive``
  and imported under its own name; left out without git history), in the same turns.

It prints MB/s of file bytes, where a MB of file goes in CPU ms (reading, zstd, CRC, the
walk's Python per file, decoding per block) and the target met / NOT met; then, per bag
set, a table of the recorder's choice of compression: the size of the chunk contents
compressed with none, lz4 and zstd at levels -1, 1, 3 (the recorder's: ``mcap``'s writer
calls ``zstandard.compress``) and 9, the compression speed (what a train computer spends
recording) and the decompression speed (what a reader spends), to weigh file size against
MB/s.

    python bench/bench_bag_decoding.py                 # 8 bags x 20 s, a 20 s 10 kHz bag
    python bench/bench_bag_decoding.py --bags 20 --seconds 60 --repeat 7
"""
from __future__ import annotations

import argparse
import importlib
import os
import struct
import subprocess
import tempfile
import time
import zlib
from pathlib import Path

import lz4.frame
import zstandard
from isal.isal_zlib import crc32
from mcap.reader import make_reader

from bogie_bringup.fleet import synthetic
from code_at import package_at
from bogie_recording import bag_reader
from bogie_recording.bag_reader import bag_files, iter_raw_records, read_messages

TARGET_MB_S = 200.0
#: The level ``mcap.writer.Writer`` (the recorder's) compresses chunks at: ``zstandard.compress``'s default.
RECORDER_ZSTD_LEVEL = 3
FORCE_TOPIC = "/bogie/forces"
T0_NS = 1_700_000_000 * 10 ** 9
REPO = Path(__file__).resolve().parents[1]
#: main before issue 14 item 4's last round (the reader that walked the summary, zlib's CRC,
#: a column of messages per nested type)
BEFORE_COMMIT = "d51b758"


def load_before(commit: str):
    """bogie_recording's reader as it was at ``commit`` (``code_at.package_at``), imported beside
    today's as ``bogie_recording_<commit>`` (its own modules and caches); returns (bag_reader
    module, None) or (None, reason)."""
    try:
        package = package_at(commit, "ros_ws/src/bogie_recording", "bogie_recording")
    except (OSError, subprocess.CalledProcessError) as exc:
        return None, f"git archive {commit} failed ({exc})"
    return importlib.import_module(f"{package.__name__}.bag_reader"), None


def load() -> str:
    return "load average " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def chunks_of(files: list[str]) -> list[tuple[bytes, int, int, str]]:
    """(compressed records, uncompressed size, CRC, compression) of every chunk of the files (mcap's index)."""
    found = []
    for path in files:
        with open(path, "rb") as stream:
            for index in make_reader(stream).get_summary().chunk_indexes:
                stream.seek(index.chunk_start_offset + 9)
                body = stream.read(index.chunk_length - 9)
                size, crc, n = struct.unpack_from("<QII", body, 16)
                found.append((body[40 + n:], size, crc, body[32:32 + n].decode()))
    return found


def cpu_ms(runs: list[tuple[str, object]], repeat: int) -> list[tuple[str, float]]:
    """(name, best CPU ms) of each run, the runs taken in turn ``repeat`` times (a burst of
    load on a shared machine then spoils one pass of each, not every pass of one)."""
    best = {name: float("inf") for name, _ in runs}
    for _ in range(repeat):
        for name, run in runs:
            started = time.process_time()
            run()
            best[name] = min(best[name], time.process_time() - started)
    return [(name, best[name] * 1e3) for name, _ in runs]


def count(messages) -> int:
    return sum(1 for _ in messages)


def decompress_into(zstd: zstandard.ZstdDecompressor, packed: bytes, out: memoryview) -> None:
    """One zstd frame into ``out`` (a reused buffer, as the reader decompresses)."""
    reader, got = zstd.stream_reader(packed), 0
    while got < len(out):
        n = reader.readinto(out[got:])
        if not n:
            break
        got += n


def measure(name: str, bags: list[str], repeat: int, before=None) -> float:
    """Print one bag set's figures (with ``before``, (commit, its bag_reader module), the older
    code's ``read_messages`` in the same turns); returns the shipped reader's MB/s of file bytes."""
    commit, older_reader = before or (None, None)
    files = [f for bag in bags for f in bag_files(bag)]
    file_mb = sum(os.path.getsize(f) for f in files) / 1e6
    chunks = chunks_of(files)
    raw_mb = sum(size for _, size, _, _ in chunks) / 1e6
    blocks = sum(count(read_messages(bag, [FORCE_TOPIC], numpy_arrays=True)) for bag in bags)
    if older_reader is not None:            # its decoders made before the timed turns, as ours
        assert sum(count(older_reader.read_messages(bag, [FORCE_TOPIC], numpy_arrays=True)) for bag in bags) == blocks
    zstd = zstandard.ZstdDecompressor()
    plain = [zstd.decompress(packed, max_output_size=size) if kind == "zstd" else packed
             for packed, size, _, kind in chunks]
    out = memoryview(bytearray(max(size for _, size, _, _ in chunks)))

    def read_files():
        for path in files:
            with open(path, "rb") as stream:
                stream.read()

    def decompress():
        for packed, size, _, kind in chunks:
            if kind == "zstd":
                decompress_into(zstd, packed, out[:size])

    def walk():
        for path in files:
            for _ in iter_raw_records(path):
                pass

    def shipped():
        for bag in bags:
            count(read_messages(bag, [FORCE_TOPIC], numpy_arrays=True))

    def one_by_one():
        saved, bag_reader.MIN_GROUP = bag_reader.MIN_GROUP, float("inf")
        try:
            shipped()
        finally:
            bag_reader.MIN_GROUP = saved

    def mcap_reader():
        for path in files:
            with open(path, "rb") as stream:
                count(make_reader(stream).iter_messages(topics=[FORCE_TOPIC], log_time_order=False))

    def mcap_ros2():
        for bag in bags:
            count(read_messages(bag, [FORCE_TOPIC]))

    def older():
        for bag in bags:
            count(older_reader.read_messages(bag, [FORCE_TOPIC], numpy_arrays=True))

    rows = cpu_ms([("read the files", read_files),
                   ("zstd decompression of the chunks (reused buffer)", decompress),
                   ("CRC-32 of the chunks, zlib", lambda: [zlib.crc32(p) for p in plain]),
                   ("CRC-32 of the chunks, ISA-L (shipped)", lambda: [crc32(p) for p in plain]),
                   ("walk (iter_raw_records)", walk),
                   ("read_messages, numpy (shipped)", shipped),
                   ("read_messages, numpy, message by message", one_by_one),
                   ("peer: mcap reader (records, no decoding)", mcap_reader)]
                  + ([(f"read_messages, numpy, the code at {commit}", older)] if before else []), repeat)
    rows += cpu_ms([("peer: mcap-ros2-support decoding", mcap_ros2)], 1)
    times = dict(rows)
    print(f"\n{name}: {len(files)} files, {len(chunks)} chunks, {file_mb:.2f} MB on disk, {raw_mb:.2f} MB "
          f"decompressed, {blocks} force blocks ({file_mb * 1e6 / max(blocks, 1) / 1e3:.1f} kB each on disk)   "
          f"{load()}")
    for what, ms in rows:
        print(f"  {what:<50} {ms:8.1f} ms CPU  {ms / file_mb:6.2f} ms per MB of file  "
              f"{file_mb / ms * 1e3:8.1f} MB/s of file")
    shipped_ms, one_ms = times["read_messages, numpy (shipped)"], times["read_messages, numpy, message by message"]
    walk_ms, peer_ms = times["walk (iter_raw_records)"], times["peer: mcap-ros2-support decoding"]
    c_ms = (times["read the files"] + times["zstd decompression of the chunks (reused buffer)"]
            + times["CRC-32 of the chunks, ISA-L (shipped)"])
    per_block = 1e3 / max(blocks, 1)
    print(f"  where a MB of file goes [CPU ms]: reading {times['read the files'] / file_mb:.2f}, zstd "
          f"{times['zstd decompression of the chunks (reused buffer)'] / file_mb:.2f}, CRC-32 "
          f"{times['CRC-32 of the chunks, ISA-L (shipped)'] / file_mb:.2f} (zlib's: "
          f"{times['CRC-32 of the chunks, zlib'] / file_mb:.2f}), the walk's Python {(walk_ms - c_ms) / file_mb:.2f} "
          f"({(walk_ms - c_ms) * 1e3 / len(files):.0f} us per file), decoding {(shipped_ms - walk_ms) / file_mb:.2f} "
          f"({(shipped_ms - walk_ms) * per_block:.1f} us per block; message by message "
          f"{(one_ms - walk_ms) * per_block:.1f}); total {shipped_ms / file_mb:.2f}")
    ours = file_mb / shipped_ms * 1e3
    print(f"  shipped {one_ms / shipped_ms:.2f}x message by message, {peer_ms / shipped_ms:.1f}x mcap-ros2-support, "
          f"{times['peer: mcap reader (records, no decoding)'] / shipped_ms:.2f}x mcap's reader without decoding; "
          f"zstd is {times['zstd decompression of the chunks (reused buffer)'] / shipped_ms:.0%} of the time")
    if before is not None:
        older_ms = times[f"read_messages, numpy, the code at {commit}"]
        print(f"  against the code at {commit} in the same turns: {older_ms:.1f} -> {shipped_ms:.1f} ms CPU "
              f"({file_mb / older_ms * 1e3:.1f} -> {ours:.1f} MB/s, {older_ms / shipped_ms:.2f}x)")
    print(f"  bag decoding, {name}: {ours:.1f} MB/s per core   "
          f"{'met' if ours >= TARGET_MB_S else 'NOT met'} (target >= {TARGET_MB_S:g} MB/s of file bytes)")
    return ours


#: The compressions the level table compares: (name, compress, decompress of (packed, size)).
def _codecs():
    codecs = [("none", lambda data: data, lambda packed, size: packed),     # the CRC alone
              ("lz4", lz4.frame.compress, lambda packed, size: lz4.frame.decompress(packed))]
    decompressor = zstandard.ZstdDecompressor()
    for level in (-1, 1, 3, 9):
        compressor = zstandard.ZstdCompressor(level=level)
        codecs.append((f"zstd {level}{' (recorder)' if level == RECORDER_ZSTD_LEVEL else ''}", compressor.compress,
                       lambda packed, size: decompressor.decompress(packed, max_output_size=size)))
    return codecs


def levels(name: str, bags: list[str], repeat: int) -> None:
    """File size against decompression speed per compression, on the bags' own chunk contents:
    what the recorder's choice costs a reader and saves a fleet's storage and uplink."""
    files = [f for bag in bags for f in bag_files(bag)]
    zstd = zstandard.ZstdDecompressor()
    plain = [zstd.decompress(packed, max_output_size=size) if kind == "zstd" else packed
             for packed, size, _, kind in chunks_of(files)]
    raw_mb = sum(map(len, plain)) / 1e6
    print(f"\n{name}: chunk contents per compression ({raw_mb:.2f} MB decompressed, {len(plain)} chunks; "
          f"CPU time, best of {repeat})   {load()}")
    print(f"  {'compression':<18} {'size':>7} {'compress':>16} {'decompress':>18} {'decompress + CRC':>26}")
    for codec, compress, decompress in _codecs():
        packed = [compress(data) for data in plain]
        packed_mb = sum(map(len, packed)) / 1e6
        (_, c_ms), (_, d_ms) = cpu_ms([("c", lambda: [compress(data) for data in plain]),
                                       ("d", lambda: [decompress(p, len(d)) for p, d in zip(packed, plain)])], repeat)
        crc_ms = dict(cpu_ms([("crc", lambda: [crc32(data) for data in plain])], repeat))["crc"]
        speeds = ("-", "-") if codec == "none" else (f"{raw_mb / c_ms * 1e3:8.0f}", f"{raw_mb / d_ms * 1e3:8.0f}")
        print(f"  {codec:<18} {packed_mb / raw_mb:6.1%} {speeds[0]:>8} MB/s raw {speeds[1]:>8} "
              f"MB/s raw {packed_mb / (d_ms + crc_ms) * 1e3:8.0f} MB/s of file")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--bags", type=int, default=8, help="synthetic fleet bags (default 8)")
    parser.add_argument("--seconds", type=float, default=20.0, help="length of each fleet bag [s] (default 20)")
    parser.add_argument("--ten-khz-seconds", type=float, default=20.0, help="length of the 10 kHz bag [s]")
    parser.add_argument("--demo-bag", type=Path, default=Path("bags/random_fra4_80kmh"),
                        help="the demo's recording, measured when it is there")
    parser.add_argument("--repeat", type=int, default=5, help="passes per figure; the best is printed")
    parser.add_argument("--no-levels", action="store_true", help="leave out the table of compressions")
    parser.add_argument("--before", default=BEFORE_COMMIT,
                        help=f"git commit of the reader to compare with in the same turns (default {BEFORE_COMMIT}; "
                             f"'' for none)")
    args = parser.parse_args()
    print(f"bench_bag_decoding: {os.cpu_count()} cores; {load()}")
    summary = []
    with tempfile.TemporaryDirectory(prefix="bench_bag_decoding_") as tmp:
        root = Path(tmp)
        fleet = []
        n = int(round(args.seconds / 1e-3))
        for k in range(args.bags):
            bag = root / f"fleet_{k:03d}"
            synthetic.write_bag(bag, synthetic.forces(n, 1e-3, seed=k), 1e-3, block_size=100,
                                start_ns=T0_NS + k * 3600 * 10 ** 9, identity={"vehicle": "V1", "bogie": "leading"})
            fleet.append(str(bag))
        live = []
        for k in range(args.bags):
            bag = root / f"live_{k:03d}"
            synthetic.write_bag(bag, synthetic.forces(n, 1e-3, seed=k), 1e-3, block_size=100,
                                start_ns=T0_NS + k * 3600 * 10 ** 9, identity={"vehicle": "V1", "bogie": "leading"},
                                chunk_max_age_s=1.0)
            live.append(str(bag))
        ten_khz = root / "ten_khz"
        synthetic.write_bag(ten_khz, synthetic.forces(int(round(args.ten_khz_seconds / 1e-4)), 1e-4, seed=99), 1e-4,
                            block_size=1000, start_ns=T0_NS)
        sets = [("synthetic fleet", "synthetic fleet (1 kHz, blocks of 100)", fleet),
                ("live-recorded fleet", "the same, a chunk a second (live recorder)", live),
                ("10 kHz bag", "10 kHz bag (blocks of 1,000)", [str(ten_khz)])]
        if args.demo_bag.exists():
            sets.append((f"demo bag {args.demo_bag}", f"the demo's bag {args.demo_bag}", [str(args.demo_bag)]))
        module, reason = load_before(args.before) if args.before else (None, "--before ''")
        before = (args.before, module) if module is not None else None
        if before is None:
            print(f"(the code before left out: {reason})")
        for name, what, bags in sets:
            summary.append((what, measure(name, bags, args.repeat, before)))
        if not args.no_levels:
            for name, _, bags in sets:
                levels(name, bags, max(1, min(3, args.repeat)))
    print("\nsummary (MB/s of file bytes per core, target >= 200):")
    for what, rate in summary:
        print(f"  {what:<48} {rate:8.1f}   {'met' if rate >= TARGET_MB_S else 'NOT met'}")


if __name__ == "__main__":
    main()
