"""Stress blocks that are counted without being stored: the whole frame's fast path.

``bogie life --all-points`` and ``bogie fleet --all-points`` count every point of the
unit-stress table (72,448 for the built-in frame). Formed and then counted, each block's
stress (n_samples x n_points float64) is written by the superposition and read back by the
rainflow scan; most of it is never needed again, because the counter keeps only the
turning points. A :class:`SuperposedStress` is a force block and the table that describes
that stress block; ``StreamingRainflow.push_source`` counts it with
:func:`superposed_reversals`, one compiled pass per tile of points which superposes a
sample (``tensor_invariants.tile_measure``, the same function as the stress node's
superposition) and at once finds the tile's reversals in it (``bogie_fatigue._kernel.row_events``,
the same function as the counter's own scan), so only the turning points leave the tile.
The arithmetic is that of superposing and then pushing, operation for operation: the
counts, residues and damages are the same bits (tests/test_superposed_rainflow.py).
"""
from __future__ import annotations

import numba
import numpy as np
from bogie_fatigue._kernel import row_events, row_marks

from .superposition import TENSOR_MEASURES
from .tensor_invariants import MEASURE_CODES, TILE_POINTS, start_tile, superposed_measure_by_component, tile_measure, \
    tile_scratch


class SuperposedStress:
    """The stress block [Pa] (n_samples, n_points) of ``measure`` under ``forces_n`` [N]
    (n_samples, n_channels, checked by the caller: ``UnitStressTable.superpose``'s rules) on
    ``table``, not formed: a stress source for ``StreamingRainflow.push_source`` (a tensor
    measure only; the thesis's scalar sum is a plain matrix product, formed as it is)."""

    def __init__(self, table, forces_n: np.ndarray, measure: str, threads: int | None = None):
        if measure not in TENSOR_MEASURES:
            raise ValueError(f"measure: {measure!r} is not one of {list(TENSOR_MEASURES)}")
        self.table = table
        forces_n = np.ascontiguousarray(forces_n, dtype=np.float64)
        # a bag's forces are read-only views of the message: copied (a few kB), so the kernel has
        # one compiled version (a read-only array is another type to numba: a second compilation
        # of the whole kernel, seconds, on the first block of a process without a warm cache)
        self.forces_n = forces_n if forces_n.flags.writeable else forces_n.copy()
        self.measure = measure
        self.threads = threads
        self.shape = (self.forces_n.shape[0], table.n_points)

    def array(self) -> np.ndarray:
        """The block itself (``UnitStressTable.superpose``)."""
        return self.table.superpose(self.forces_n, self.measure, self.threads)

    def first_row(self) -> np.ndarray:
        """Row 0 of the block."""
        return superposed_measure_by_component(self.table._by_component, self.forces_n[:1], self.measure, 1)[0]

    def scan(self, first, c0, c1, prev_row, dirn, dscr, ev_at, ev_val, last_row, abs_max) -> int:
        """The events of the points c0..c1-1 in rows ``first``.. (see :func:`superposed_reversals`)."""
        return superposed_reversals(self.table._by_component, self.forces_n[first:], MEASURE_CODES[self.measure], c0,
                                    c1, prev_row, dirn, dscr, ev_at, ev_val, last_row, abs_max)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def superposed_reversals(unit, forces, code, c0, c1, prev_row, dirn, dscr, ev_at, ev_val, last_row, abs_max):
    """``bogie_fatigue._kernel.scan_reversals`` of the stress block measure ``code`` of
    ``forces @ unit`` (``unit`` component-major, as ``_superposed_measure`` takes it) for the
    points ``c0 <= j < c1``, without forming the block.

    Per tile of TILE_POINTS points and per sample: the tile's row of stress
    (``tile_measure``), then its events against the previous row (``row_events``); the two
    rows swap buffers. Events are listed tile by tile, row by row (time order per point, all
    the counter needs), in the format of ``scan_reversals``.
    Also writes the points' last row to ``last_row`` and the largest |stress| to
    ``abs_max[0]``. Returns the number of events (those beyond the buffers' size are
    counted, not stored: the caller grows them and runs the scan again), or -1 if a stress
    is NaN or infinite. Reads and writes only the points c0..c1-1 of the per-point arrays.
    """
    n = forces.shape[0]
    tile = tile_scratch(unit.shape[0])
    marks = row_marks(TILE_POINTS)
    prev, row = np.empty(TILE_POINTS), np.empty(TILE_POINTS)
    peak = np.empty(TILE_POINTS)
    for c in range(c0, c1):
        dscr[c] = dirn[c]
    nev = 0
    top = 0.0
    for t0 in range(c0, c1, TILE_POINTS):
        w = min(c1, t0 + TILE_POINTS) - t0
        n_active = start_tile(unit, t0, w, tile)
        marks[0][:] = 0
        for jj in range(w):
            prev[jj] = prev_row[t0 + jj]
            peak[jj] = 0.0
        ds = dscr[t0:t0 + w]
        for s in range(n):
            tile_measure(tile, n_active, forces[s], w, code, row)
            nev = row_events(row[:w], prev[:w], ds, (s << 32) + t0, marks, ev_at, ev_val, nev)
            if nev < 0:
                return -1
            for jj in range(w):        # per point, not a reduction: vectorised
                peak[jj] = max(peak[jj], abs(row[jj]))
            prev, row = row, prev
        for jj in range(w):
            last_row[t0 + jj] = prev[jj]
            top = max(top, peak[jj])
    abs_max[0] = top
    return nev
