"""Force blocks in, hotspot stresses out, with the input rules of the stress node (ROS-free).

One :class:`ForceStage` is what ``stress_node`` does with each force block, and what
``bogie life`` does with each recorded one, so both give the same stresses from the same
blocks: the content is checked first (channels, shape, period, finite and plausible
forces: :func:`~bogie_stress.force_blocks.block_forces`), then the block's stream
identity (:mod:`bogie_common.stream_integrity`: a repeat or an implausible jump is
refused, a gap is counted), and only an accepted block moves its stream on and is
superposed on the unit-stress table.
"""
from __future__ import annotations

import time

import numpy as np
from bogie_common.stream_integrity import BlockId, SequenceTracker, Verdict

from .force_blocks import MAX_ABS_FORCE_N, ForceBlockError, block_forces
from .superposed_rainflow import SuperposedStress
from .superposition import TENSOR_MEASURES, THESIS_MEASURE


class ForceBlockRejected(ForceBlockError):
    """A refused block; ``verdict`` is the sequence verdict (None for a content fault)."""

    def __init__(self, message: str, verdict: Verdict | None = None):
        super().__init__(message)
        self.verdict = verdict


class ForceStage:
    """Checks and superposes force blocks on ``table`` (see the module docstring)."""

    def __init__(self, table, measure: str, max_abs_force_n: float = MAX_ABS_FORCE_N,
                 tracker: SequenceTracker | None = None, threads: int | None = None, deferred: bool = False,
                 precision: str = "float64"):
        if not max_abs_force_n > 0:
            raise ValueError(f"max_abs_force_n: must be > 0, got {max_abs_force_n}")
        self.table = table
        self.measure = measure
        self.max_abs_force_n = float(max_abs_force_n)
        self.tracker = tracker or SequenceTracker()
        self.threads = threads  # of the superposition (None or 0: every core)
        # a lone block's stress of a tensor measure as a SuperposedStress (superpose_blocks)
        self.deferred = bool(deferred) and measure in TENSOR_MEASURES
        self.precision = precision  # of a deferred block (SuperposedStress; float32: the screening map)
        self.blocks_accepted = 0
        self.blocks_rejected = 0
        self.last_rejection = ""

    def warm_up(self) -> float:
        """Compile (or load from numba's cache) the kernels :meth:`process` runs, with one
        zero-force sample, so that the first block does not wait for the compiler; nothing
        is counted. Returns the seconds it took."""
        start = time.perf_counter()
        self.table.superpose(np.zeros((1, len(self.table.channels))), self.measure, self.threads)
        return time.perf_counter() - start

    def process(self, block: BlockId, channel_names, n_samples: int, data_n,
                sample_period_s: float) -> tuple[np.ndarray, Verdict]:
        """(stress (n_samples, n_hotspots) [Pa], verdict) of an accepted block; raises
        :class:`ForceBlockRejected` (nothing changed but the rejection count) otherwise."""
        forces, verdict = self.check(block, channel_names, n_samples, data_n, sample_period_s)
        return self.table.superpose(forces, self.measure, self.threads), verdict

    def check(self, block: BlockId, channel_names, n_samples: int, data_n,
              sample_period_s: float) -> tuple[np.ndarray, Verdict]:
        """:meth:`process` without the superposition: (forces (n_samples, n_channels) [N] in
        the table's channel order, verdict) of an accepted block, which moves its stream on
        and is counted; :meth:`superpose_blocks` then turns several such blocks into stress."""
        try:
            forces = block_forces(channel_names, n_samples, data_n, sample_period_s,
                                  self.table.channels, self.max_abs_force_n)
        except ForceBlockError as error:
            self._refuse(f"block {block} refused: {error}")
        verdict = self.tracker.check(block)
        self.tracker.commit(verdict)
        if not verdict.accepted:
            self._refuse(verdict.message, verdict)
        self.blocks_accepted += 1
        return forces, verdict

    def superpose_blocks(self, forces: list[np.ndarray]) -> np.ndarray:
        """Stress [Pa] of consecutive checked blocks' forces, their rows one after the other:
        for the tensor measures one kernel call over all of them (the kernel computes each
        sample alone, so the bits are those of one call per block); the thesis measure is a
        BLAS product, whose bits depend on the number of rows, so it stays one product per
        block, as the live stress node computes it.

        ``deferred`` and a single block (a batch of one: a whole-frame block is one alone, see
        ``bogie_bringup.life_cli.BATCH_VALUES``): the stress as a
        :class:`~bogie_stress.superposed_rainflow.SuperposedStress`, for the fatigue monitor
        to count as it is superposed, never formed (the same bits)."""
        if self.deferred and len(forces) == 1:
            return SuperposedStress(self.table, forces[0], self.measure, self.threads, self.precision)
        if self.measure == THESIS_MEASURE:
            return np.concatenate([self.table.superpose(f, self.measure, self.threads) for f in forces])
        return self.table.superpose(forces[0] if len(forces) == 1 else np.concatenate(forces), self.measure,
                                    self.threads)

    def unreadable(self, message: str) -> None:
        """Count a refused block that could not even be read (bytes that are no force block:
        no content, no identity to check)."""
        self.blocks_rejected += 1
        self.last_rejection = message

    def _refuse(self, message: str, verdict: Verdict | None = None):
        self.blocks_rejected += 1
        self.last_rejection = message
        raise ForceBlockRejected(message, verdict)
