"""On-line fatigue monitor: input checks, accounting, damage state and its checkpoint.

ROS-free core of ``fatigue_node`` (also usable for log replay): it takes stress blocks
(sequence number, hotspot identity, samples), rejects bad ones *before* touching the
damage state, feeds good ones to one :class:`~bogie_fatigue.rainflow.StreamingRainflow`
(one channel per hotspot), and reports the damage, rates, remaining life and a health
level (OK / WARN / ERROR) with counts.

Input rules, in this order (each rejection raises :class:`BlockRejected`, counts it, and
changes nothing else): the content first — the hotspot set must stay the one of the first
block (unless ``reset``); the data size must match ``n_samples x n_hotspots``; samples,
the sample period, speed and distance must be finite; every stress within the
plausibility bound ``max_abs_stress_pa`` (default 10 x Sut) and the speed within
MAX_SPEED_M_S — then the block's stream identity (source, run, sequence of the force
block it came from) by the rules of :mod:`bogie_common.stream_integrity`: a repeat or an
implausible jump is refused, a gap is accepted and counted with its size, a new run (a
restarted source) starts its own sequence space. Only an accepted block moves its stream
on, so a rejected one never shifts the expected sequence.

``elapsed_s`` and ``distance_m`` sum the accepted blocks (duration and speed x duration),
so the damage rates per hour and per km are both rates over the data that was counted.
"""
import copy
import math
from dataclasses import dataclass

import numpy as np
from bogie_common.stream_integrity import MAX_JUMP_BLOCKS, BlockId, SequenceTracker

from . import checkpoint, damage
from .rainflow import ResidueOverflowError, StreamingRainflow, warm_up

OK, WARN, ERROR = 0, 1, 2
LEVEL_NAMES = {OK: "OK", WARN: "WARN", ERROR: "ERROR"}
REJECT_REASONS = ("hotspot_set", "shape", "non_finite", "implausible", "repeat", "jump", "residue_overflow")
#: Default plausibility bound of a stress as a multiple of the ultimate strength Sut
#: (model_config.MONITOR_PARAMETERS, plausibility.max_stress_over_sut).
MAX_STRESS_OVER_SUT = 10.0
#: Largest plausible running speed [m/s] (540 km/h, above every wheel-rail speed record).
MAX_SPEED_M_S = 150.0


class BlockRejected(ValueError):
    """A stress block was refused; ``reason`` is one of REJECT_REASONS."""

    def __init__(self, reason, message):
        super().__init__(message)
        self.reason = reason


@dataclass(frozen=True)
class Hotspots:
    """Identity of the stress columns: FE element id, stress point, label (same order)."""
    element_ids: tuple
    points: tuple
    labels: tuple

    @classmethod
    def of(cls, element_ids, points, labels):
        try:       # one conversion of the whole array: a block carries 1,000s of ids
            ids = tuple(np.asarray(element_ids, dtype=np.int64).reshape(-1).tolist())
        except (TypeError, ValueError, OverflowError):
            raise ValueError("hotspots: element_ids must be integers") from None
        pts, lab = tuple(map(str, points)), tuple(map(str, labels))
        if not (len(ids) == len(pts) == len(lab)) or not ids:
            raise ValueError(f"hotspots: element_ids/points/labels need equal non-zero lengths, got "
                             f"{len(ids)}/{len(pts)}/{len(lab)}")
        return cls(ids, pts, lab)

    def __len__(self):
        return len(self.element_ids)

    def carried_by(self, element_ids, points, labels):
        """True when a block's (element_ids, points, labels) are this set, as they are: the
        check of the common case (every block of a run carries its set) without building a
        new set, which for 1,000s of hotspots costs more than the block's rainflow count."""
        try:
            return (len(element_ids) == len(self.element_ids) and tuple(points) == self.points
                    and tuple(labels) == self.labels and tuple(element_ids) == self.element_ids)
        except TypeError:   # not sequences: let ``of`` say what is wrong
            return False


def _samples(data):
    """Stress samples as an array: float32 kept as it is (the counter reads it as the float64
    of the same values, bit for bit, from half the bytes), anything else as float64."""
    data = np.asarray(data)
    return data if data.dtype == np.float32 else np.asarray(data, dtype=np.float64)


def _is_source(data) -> bool:
    """Whether ``data`` is a stress source (``StreamingRainflow.push_source``), not samples."""
    return not isinstance(data, np.ndarray) and hasattr(data, "scan")


class FatigueMonitor:
    """Damage state of a set of hotspots fed with stress blocks [Pa]."""

    def __init__(self, model, critical_damage=1.0, warn_damage=0.5, error_damage=1.0, max_residue=1 << 20,
                 max_abs_stress_pa=None, max_sequence_jump=MAX_JUMP_BLOCKS, threads=None):
        for name, v in (("critical_damage", critical_damage), ("warn_damage", warn_damage),
                        ("error_damage", error_damage)):
            if not (math.isfinite(v) and v > 0):
                raise ValueError(f"{name}: must be finite and > 0, got {v}")
        if warn_damage > error_damage:
            raise ValueError(f"warn_damage ({warn_damage}) must not exceed error_damage ({error_damage})")
        self.model = model
        self.critical_damage = float(critical_damage)
        self.warn_damage = float(warn_damage)
        self.error_damage = float(error_damage)
        self.max_residue = int(max_residue)
        self.threads = threads       # of the rainflow kernel (StreamingRainflow; None or 0: every core)
        if max_abs_stress_pa is None:
            max_abs_stress_pa = MAX_STRESS_OVER_SUT * float((model.material or {}).get("sut_pa", math.inf))
        if not max_abs_stress_pa > 0:
            raise ValueError(f"max_abs_stress_pa: must be > 0, got {max_abs_stress_pa}")
        self.max_abs_stress_pa = float(max_abs_stress_pa)
        self.tracker = SequenceTracker(max_jump=max_sequence_jump)
        self.reset()

    def reset(self):
        """Forget everything: the next block defines the hotspot set."""
        self.hotspots = None
        self.stream = None
        self.tracker.reset()
        self.blocks_accepted = 0
        self.blocks_rejected = 0
        self.rejections = {r: 0 for r in REJECT_REASONS}
        self.last_rejection = ""
        self.elapsed_s = 0.0
        self.distance_m = 0.0
        self.last_stamp_ns = 0

    def warm_up(self):
        """Compile (or load from numba's cache) the kernels :meth:`accept` and
        :meth:`snapshot` run, so that the first block does not wait for the compiler;
        the state is untouched. Returns the seconds it took (``rainflow.warm_up``)."""
        return warm_up(self.model)

    @property
    def last_block(self):
        """BlockId of the last accepted block (None before the first)."""
        return self.tracker.last

    @property
    def last_sequence(self):
        return None if self.tracker.last is None else self.tracker.last.sequence

    @property
    def sequence_gaps(self):
        return self.tracker.gaps

    @property
    def blocks_missing(self):
        return self.tracker.blocks_missing

    # ------------------------------------------------------------------ input
    def unreadable(self, message):
        """Refuse a block whose bytes are no stress block (reason ``shape``): counted like any
        refused block; raises BlockRejected."""
        self._reject("shape", message)

    def _reject(self, reason, message):
        self.blocks_rejected += 1
        self.rejections[reason] += 1
        self.last_rejection = message
        raise BlockRejected(reason, message)

    def accept(self, block, hotspots, data_pa, n_samples, sample_period_s, speed_m_s=0.0, distance_m=0.0,
               stamp_ns=0):
        """Check and count one stress block; raises BlockRejected (state unchanged) if refused.

        ``block``: the :class:`~bogie_common.stream_integrity.BlockId` of the force block it
        came from (an int is a sequence of an unnamed stream).
        ``hotspots``: a :class:`Hotspots` or (element_ids, points, labels).
        ``data_pa``: row-major samples (n_samples x n_hotspots), flat or 2-D.
        ``stamp_ns``: time of the first sample; ``distance_m``/``speed_m_s`` at the first sample.
        The values are checked from the largest |stress| that the counting kernel's first pass
        finds (``StreamingRainflow.push``/``push_source`` with ``check``: on the kernel's
        threads, no pass of its own), before anything changes, by the same rules. For samples,
        the rules that do not need the values are tried first, and the kernel itself refuses a
        block beyond the plausibility bound (``push`` with ``max_abs``), so that a good block is
        scanned and counted in one hand-over to the threads; a refused one is judged then.
        """
        source = _is_source(data_pa)
        data = data_pa if source else _samples(data_pa)
        n_hotspots = self._width(hotspots, data_pa if source else None)
        n = int(n_samples)
        checked = []

        def check(peak):
            checked.append(self._checked(block, hotspots, data, n_samples, sample_period_s, speed_m_s, distance_m,
                                         peak))

        if not n_hotspots or n < 0 or (data.shape != (n, n_hotspots) if source else data.size != n * n_hotspots):
            check(0.0)     # refused (hotspot set, shape) before a scan
            raise ValueError(f"block {block}: {data.shape} values for {n_samples} samples x {n_hotspots} hotspots")
        stream = self.stream or StreamingRainflow(n_hotspots, model=self.model, max_residue=self.max_residue,
                                                  threads=self.threads)
        try:
            if source:
                stream.push_source(data, check)
            else:
                rules = (block, hotspots, data, n_samples, sample_period_s, speed_m_s, distance_m)
                # a block a later rule refuses is judged on its values first (they come first)
                checked.append(self._checked(*rules, tentative=True) or self._checked(*rules))
                stream.push(data.reshape(n, n_hotspots), check, max_abs=self.max_abs_stress_pa)
        except ResidueOverflowError as exc:
            self._reject("residue_overflow", f"block {checked[0][0]}: {exc}")
        block, hotspots, _, verdict = checked[0]
        self.stream = stream
        self._counted(verdict, hotspots, n, sample_period_s, speed_m_s, stamp_ns)
        return verdict

    def _width(self, hotspots, source):
        """The number of hotspots a block is counted with: the running state's, else the
        block's own (a source's width, or its hotspots'; None if they cannot be read)."""
        if self.hotspots is not None:
            return len(self.hotspots)
        if source is not None:
            return source.shape[1]
        try:
            return len(hotspots) if isinstance(hotspots, Hotspots) else len(hotspots[0])
        except (TypeError, IndexError):     # ``_checked`` says what is wrong
            return None

    def accept_blocks(self, blocks) -> int:
        """:meth:`accept` of each block of ``blocks`` in turn (each a tuple of all its arguments:
        block, hotspots, data_pa, n_samples, sample_period_s, speed_m_s, distance_m, stamp_ns),
        with one push of the accepted blocks' samples, one after the other, instead of one per
        block; returns how many were accepted (the others are counted as accept counts them).

        The same state as accepting them one by one: the checks and the stream identity are
        still per block, and rainflow counting is exact under any split of the history. A
        residue overflow refuses a block, not the batch, so then the batch is undone and
        accepted block by block (the push changed nothing: the limit is checked first)."""
        if any(_is_source(args[2]) for args in blocks):    # counted as they are scanned: one by one
            return sum(self._accepted(args) for args in blocks)
        saved = self._bookkeeping()
        accepted = []
        for block, hotspots, data_pa, n_samples, period_s, speed_m_s, distance_m, stamp_ns in blocks:
            try:
                _, hotspots, data, verdict = self._checked(block, hotspots, data_pa, n_samples, period_s, speed_m_s,
                                                           distance_m)
            except BlockRejected:
                continue
            self._counted(verdict, hotspots, data.shape[0], period_s, speed_m_s, stamp_ns)
            accepted.append(data)
        if not accepted:
            return 0
        stream = self.stream or StreamingRainflow(len(self.hotspots), model=self.model,
                                                  max_residue=self.max_residue, threads=self.threads)
        try:
            stream.push(accepted[0] if len(accepted) == 1 else np.concatenate(accepted))
        except ResidueOverflowError:
            self._restore(saved)
            return sum(self._accepted(args) for args in blocks)
        self.stream = stream
        return len(accepted)

    def _accepted(self, args) -> bool:
        """:meth:`accept` of one block's arguments: whether it was accepted."""
        try:
            self.accept(*args)
        except BlockRejected:
            return False
        return True

    def _checked(self, block, hotspots, data_pa, n_samples, sample_period_s, speed_m_s=0.0, distance_m=0.0,
                 peak=None, tentative=False):
        """The input rules of :meth:`accept`, all but the residue's: (block id, hotspots,
        samples (n_samples, n_hotspots), stream verdict), or BlockRejected (a refused
        sequence moves its stream's bookkeeping on, as the tracker's rules say). For a stress
        source ``data_pa``, ``peak`` is its largest |stress| (NaN if not finite; the samples
        returned are None): its values are formed only to say why they are refused.
        ``tentative`` (samples): the rule on the values is left to the counter (``push`` with
        ``max_abs``), and None is returned, with nothing changed, where a rule after it
        (speed, sequence) would refuse the block: which rule refuses it depends on its values."""
        if not isinstance(block, BlockId):
            block = BlockId("", "", int(block))
        if not isinstance(hotspots, Hotspots) and self.hotspots is not None and self.hotspots.carried_by(*hotspots):
            hotspots = self.hotspots
        elif not isinstance(hotspots, Hotspots):
            try:
                hotspots = Hotspots.of(*hotspots)
            except ValueError as exc:
                self._reject("shape", f"block {block}: {exc}")
        if self.hotspots is not None and hotspots is not self.hotspots and hotspots != self.hotspots:
            self._reject("hotspot_set", f"block {block}: hotspot set changed ({len(hotspots)} hotspots, "
                                        f"expected the {len(self.hotspots)} of the running state); reset to accept it")
        n = int(n_samples)
        source = _is_source(data_pa)
        data = None if source else _samples(data_pa)
        size = (data_pa.shape[0] * data_pa.shape[1] if data_pa.shape[1] == len(hotspots) else -1) if source \
            else data.size
        if n < 0 or size != n * len(hotspots):
            self._reject("shape", f"block {block}: {data_pa.shape if source else data.size} values for n_samples={n} "
                                  f"x {len(hotspots)} hotspots")
        if not (math.isfinite(sample_period_s) and sample_period_s > 0):
            self._reject("non_finite", f"block {block}: sample_period_s={sample_period_s} is not finite > 0")
        if not (math.isfinite(speed_m_s) and math.isfinite(distance_m)):
            self._reject("non_finite", f"block {block}: speed/distance not finite")
        if not source:
            data = data.reshape(n, len(hotspots))
            if tentative:
                verdict = self.tracker.check(block)
                return (block, hotspots, data, verdict) if verdict.accepted and abs(speed_m_s) <= MAX_SPEED_M_S \
                    else None
            if peak is None:
                peak = float(np.abs(data).max()) if data.size else 0.0
        if not (math.isfinite(peak) and peak <= self.max_abs_stress_pa):     # one reduction for a good block
            values = np.asarray(data_pa.array(), dtype=np.float64) if source else data
            if not np.isfinite(values).all():
                bad = np.argwhere(~np.isfinite(values))[0]
                self._reject("non_finite", f"block {block}: NaN/Inf at sample {bad[0]}, hotspot {bad[1]}")
            bad = np.unravel_index(int(np.abs(values).argmax()), values.shape)
            self._reject("implausible", f"block {block}: implausible stress {values[bad]:.4g} Pa (|S| > "
                                        f"{self.max_abs_stress_pa:.4g} Pa) at sample {bad[0]}, hotspot {bad[1]}")
        if abs(speed_m_s) > MAX_SPEED_M_S:
            self._reject("implausible", f"block {block}: implausible speed {speed_m_s:g} m/s")
        verdict = self.tracker.check(block)
        if not verdict.accepted:
            self.tracker.commit(verdict)
            self._reject(verdict.kind, verdict.message)
        return block, hotspots, data, verdict

    def _counted(self, verdict, hotspots, n, sample_period_s, speed_m_s, stamp_ns=0):
        """An accepted block's bookkeeping: its stream moves on, its duration and distance count."""
        self.tracker.commit(verdict)
        self.hotspots = hotspots
        self.blocks_accepted += 1
        duration = n * sample_period_s
        self.elapsed_s += duration
        self.distance_m += abs(float(speed_m_s)) * duration
        self.last_stamp_ns = int(stamp_ns) + int(round(max(n - 1, 0) * sample_period_s * 1e9))

    def _bookkeeping(self):
        """Everything but the counter that :meth:`accept` changes (for :meth:`_restore`)."""
        return (copy.deepcopy(vars(self.tracker)), self.hotspots, self.blocks_accepted, self.blocks_rejected,
                dict(self.rejections), self.last_rejection, self.elapsed_s, self.distance_m, self.last_stamp_ns)

    def _restore(self, saved):
        tracker, *rest = saved
        vars(self.tracker).update(tracker)
        (self.hotspots, self.blocks_accepted, self.blocks_rejected, self.rejections, self.last_rejection,
         self.elapsed_s, self.distance_m, self.last_stamp_ns) = rest

    # ---------------------------------------------------------------- results
    def snapshot(self):
        """Current damage state (dict of arrays and scalars; arrays empty before the first block)."""
        n = len(self.hotspots) if self.hotspots else 0
        if self.stream is None:
            zeros = np.zeros(n)
            closed = with_res = cycles = max_range = zeros
        else:
            closed = self.stream.damage
            with_res = self.stream.damage_with_residue
            cycles = self.stream.cycles_counted
            max_range = self.stream.max_range
        per_km = damage.damage_rate(with_res, self.distance_m / 1e3)
        per_h = damage.damage_rate(with_res, self.elapsed_s / 3600.0)
        return {
            "damage_closed": closed, "damage_with_residue": with_res, "cycles_counted": cycles,
            "max_range_pa": max_range, "damage_rate_per_km": per_km, "damage_rate_per_hour": per_h,
            "remaining_life_km": damage.remaining(with_res, per_km, self.critical_damage),
            "remaining_life_hours": damage.remaining(with_res, per_h, self.critical_damage),
            "critical_index": int(np.argmax(with_res)) if n else 0,
        }

    def status(self, snap=None):
        """(level, message, key/value pairs) for the diagnostics."""
        snap = snap or self.snapshot()
        d = snap["damage_with_residue"]
        worst = float(d.max()) if d.size else 0.0
        level, parts = OK, []
        if worst >= self.error_damage:
            level, parts = ERROR, [f"damage {worst:.3g} >= error threshold {self.error_damage:g}"]
        elif worst >= self.warn_damage:
            level, parts = WARN, [f"damage {worst:.3g} >= warn threshold {self.warn_damage:g}"]
        if self.rejections["hotspot_set"] or self.rejections["residue_overflow"]:
            level = ERROR
        if self.blocks_rejected:
            level = max(level, WARN)
            parts.append(f"{self.blocks_rejected} block(s) rejected, last: {self.last_rejection}")
        if self.sequence_gaps:
            level = max(level, WARN)
            parts.append(f"{self.sequence_gaps} sequence gap(s), {self.blocks_missing} block(s) missing")
        values = {"blocks_accepted": self.blocks_accepted, "blocks_rejected": self.blocks_rejected,
                  "sequence_gaps": self.sequence_gaps, "blocks_missing": self.blocks_missing,
                  "max_damage": worst, "critical_index": snap["critical_index"],
                  **{f"rejected_{k}": v for k, v in self.rejections.items()}}
        return level, "; ".join(parts) or "OK", values

    # ------------------------------------------------------------ checkpoint
    _SCALARS = ("blocks_accepted", "blocks_rejected", "rejections", "last_rejection", "elapsed_s",
                "distance_m", "last_stamp_ns")

    def save(self, path):
        """Write the complete state atomically to ``path`` (see ``checkpoint``)."""
        meta = checkpoint.model_meta(self.model)
        meta["counters"] = {k: getattr(self, k) for k in self._SCALARS}
        meta["streams"] = self.tracker.get_state()
        meta["hotspots"] = None if self.hotspots is None else {
            "element_ids": list(self.hotspots.element_ids), "points": list(self.hotspots.points),
            "labels": list(self.hotspots.labels)}
        arrays = self.stream.get_state() if self.stream is not None else {}
        checkpoint.write(path, arrays, meta)

    def restore(self, path):
        """Replace the state by the checkpoint at ``path`` (CheckpointError / CheckpointModelMismatch).

        A version-1 checkpoint (before blocks carried a run identity) resumes with its
        damage, counts and distance; its stream positions are not carried over, so the next
        block of any run is accepted as a new run.
        """
        arrays, meta = checkpoint.read(path)
        checkpoint.check_model(path, meta, self.model)
        try:
            counters = dict(meta["counters"])
            if meta["version"] == 1:
                start, end = counters.pop("distance_start_m"), counters.pop("distance_end_m")
                counters["distance_m"] = 0.0 if start is None else end - start
                old = counters["rejections"]
                counters["rejections"] = {"repeat": old.pop("duplicate", 0) + old.pop("out_of_order", 0), **old}
            hs = meta["hotspots"]
            hotspots = None if hs is None else Hotspots.of(hs["element_ids"], hs["points"], hs["labels"])
            stream = None
            if arrays:
                stream = StreamingRainflow.from_state(arrays, model=self.model, max_residue=self.max_residue,
                                                      threads=self.threads)
                if hotspots is None or stream.n_channels != len(hotspots):
                    raise ValueError("hotspot count differs from the state")
            values = {k: counters[k] for k in self._SCALARS}
            values["rejections"] = {r: int(values["rejections"].get(r, 0)) for r in REJECT_REASONS}
            tracker = SequenceTracker(self.tracker.max_jump, self.tracker.resync_blocks, self.tracker.max_runs)
            if meta["version"] == 1:
                tracker.gaps, tracker.blocks_missing = int(counters["sequence_gaps"]), int(counters["blocks_missing"])
            else:
                tracker.set_state(meta["streams"])
        except (KeyError, TypeError, ValueError) as exc:
            raise checkpoint.CheckpointError(f"{path}: inconsistent checkpoint ({exc})") from None
        self.reset()
        self.hotspots, self.stream, self.tracker = hotspots, stream, tracker
        for k, v in values.items():
            setattr(self, k, v)
