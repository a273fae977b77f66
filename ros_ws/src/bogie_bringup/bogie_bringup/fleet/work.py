"""The work of a fleet run, ROS-free and picklable: one bag -> counter state and exposure;
two consecutive results -> their join.

A bag goes through exactly the steps of ``bogie life`` (``life_cli.read_bag``: force
blocks -> the stress node's superposition with the same table and measure -> the fatigue
node's checks and counting), with the counter a ``SegmentRainflow`` so that the bags of
a bogie can be joined exactly afterwards (``bogie_fatigue.rainflow.combine``).  A bag that
cannot be read (corrupt, cut short, not ours) gives a :class:`BagFailure` instead, so the
job goes on; joins carry the failures of their bags along (:func:`join`).  Memory: one
chunk of the file and one batch of blocks at a time plus the counter state (the bag is
streamed).
"""
from __future__ import annotations

import copy
import hashlib
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path

from bogie_common.stream_integrity import MAX_JUMP_BLOCKS, SequenceTracker
from bogie_fatigue.rainflow import SegmentRainflow, combine
from bogie_stress.force_blocks import MAX_ABS_FORCE_N

from .inputs import BagIdentity, Listed, identify


@dataclass(frozen=True)
class StressSetup:
    """What the stress node would use: a table file, the points taken from it, the measure,
    and its input rules (plausibility bound of a force, largest sequence jump).

    ``points`` empty: every point of the table (the whole frame). ``precision``: ``float32``
    counts it by the float32 screening kernel (``bogie_stress.superposed_rainflow``)."""

    table_path: str
    points: tuple = ()
    measure: str = "signed_von_mises"
    max_abs_force_n: float = MAX_ABS_FORCE_N
    max_sequence_jump: int = MAX_JUMP_BLOCKS
    precision: str = "float64"

    def table(self):
        return _load_table(self.table_path, self.points)

    def stage(self, threads: int | None = None):
        """The stress node's ForceStage: this table, measure and input rules (its stress
        counted without being formed, ``deferred``: the same bits, see
        ``bogie_stress.superposed_rainflow``)."""
        from bogie_stress.force_stage import ForceStage

        return ForceStage(self.table(), self.measure, self.max_abs_force_n,
                          SequenceTracker(max_jump=self.max_sequence_jump), threads, deferred=True,
                          precision=self.precision)

    def digest(self) -> str:
        """SHA-256 of the table file, the points, the measure and the input rules: what the
        counted stresses depend on."""
        h = hashlib.sha256(file_digest(self.table_path).encode())
        h.update(repr((tuple(map(str, self.points)), self.measure, float(self.max_abs_force_n),
                       int(self.max_sequence_jump))).encode())
        if self.precision != "float64":      # (float64 ledgers keep their digests)
            h.update(self.precision.encode())
        return h.hexdigest()


@lru_cache(maxsize=4)
def _load_table(path: str, points: tuple):
    """The table as the stress node builds it, once per worker process."""
    from bogie_stress import UnitStressTable

    table = UnitStressTable.load(path)
    return table.select(points) if points else table


@lru_cache(maxsize=16)
def file_digest(path: str) -> str:
    """SHA-256 of a table file, once per process (what the recorder stores as ``table_digest``)."""
    from bogie_stress.op2_file import sha256_of

    return sha256_of(Path(path))


@dataclass
class BagCount:
    """Counted bags of one bogie, consecutive in time: counter state and exposure."""

    unit: str
    bags: list                    # BagIdentity, in time order
    counter: SegmentRainflow
    distance_m: float
    elapsed_s: float
    blocks_accepted: int
    blocks_rejected: int
    sequence_gaps: int
    labels: tuple = field(default=())
    failures: list = field(default_factory=list)      # BagFailure of this range's bags left out, in time order


@dataclass
class BagFailure:
    """A bag left out of the count, and why."""

    bag: str
    reason: str


def count_bag(identity: BagIdentity, setup: StressSetup, monitor_prototype) -> BagCount | BagFailure:
    """One bag through stress and fatigue (``bogie life``'s steps); never raises for a bad bag."""
    from ..life_cli import read_bag

    monitor = copy.deepcopy(monitor_prototype)
    try:
        table = setup.table()
        monitor.stream = SegmentRainflow(table.n_points, model=monitor.model, max_residue=monitor.max_residue,
                                         threads=monitor.threads)
        read_bag(identity.bag, monitor, setup.stage(monitor.threads), strict=True)
    except (ValueError, OSError, EOFError, RuntimeError) as exc:   # the reader's and checks' errors
        return BagFailure(identity.bag, f"{type(exc).__name__}: {exc}")
    return BagCount(identity.unit, [identity], monitor.stream, monitor.distance_m, monitor.elapsed_s,
                    monitor.blocks_accepted, monitor.blocks_rejected, monitor.sequence_gaps, tuple(table.labels()))


@dataclass(frozen=True)
class Known:
    """What a ledger holds already: the digests of the bags it counted, and per bogie the
    start of the last of them (a bag may not start before it)."""

    digests: frozenset = frozenset()
    last_start_ns: dict = field(default_factory=dict)

    def counted(self, identity: BagIdentity) -> bool:
        return identity.digest in self.digests

    def too_old(self, identity: BagIdentity) -> bool:
        return identity.unit in self.last_start_ns and identity.start_ns <= self.last_start_ns[identity.unit]


def identify_quietly(listed: Listed) -> BagIdentity | BagFailure:
    """``inputs.identify``, a bag that cannot be read a BagFailure."""
    try:
        return identify(listed)
    except (ValueError, OSError, EOFError, RuntimeError) as exc:
        return BagFailure(listed.bag, f"{type(exc).__name__}: {exc}")


def count_identified(identity, setup: StressSetup, monitor_prototype, known: Known):
    """The count of an identified bag (:func:`count_bag`), or None when ``identity`` is a
    :class:`BagFailure`, or ``known`` says the ledger has the bag or it starts too early
    (the engine then reports it). A task that takes its identity task's result on the
    worker that made it: the count starts without a round trip to the client."""
    if isinstance(identity, BagFailure) or known.counted(identity) or known.too_old(identity):
        return None
    return count_bag(identity, setup, monitor_prototype)


def join_all(*results):
    """Consecutive results of one bogie (:func:`join`), left to right: one task of a
    bogie's tree."""
    joined = results[0]
    for result in results[1:]:
        joined = join(joined, result)
    return joined


def failures_of(result) -> list:
    """The bags left out of a count task's or a join's result (BagFailure, in time order)."""
    if isinstance(result, BagFailure):
        return [result]
    return list(result) if isinstance(result, list) else list(result.failures)


def join(first, second):
    """Two consecutive results of one bogie (a :class:`BagCount`, a :class:`BagFailure`, or
    a list of failures when every bag of a range failed) as one: the counts joined, the
    failures kept in time order, so the root of a tree holds every bag left out."""
    failures = failures_of(first) + failures_of(second)
    counts = [r for r in (first, second) if isinstance(r, BagCount)]
    if not counts:
        return failures
    if len(counts) == 1:
        return replace(counts[0], failures=failures)
    first, second = counts
    return BagCount(first.unit, first.bags + second.bags, combine(first.counter, second.counter),
                    first.distance_m + second.distance_m, first.elapsed_s + second.elapsed_s,
                    first.blocks_accepted + second.blocks_accepted, first.blocks_rejected + second.blocks_rejected,
                    first.sequence_gaps + second.sequence_gaps, first.labels or second.labels, failures)
