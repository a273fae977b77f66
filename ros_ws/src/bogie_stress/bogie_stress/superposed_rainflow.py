"""Stress blocks that are counted without being stored: the whole frame's fast path.

``bogie life --all-points`` and ``bogie fleet --all-points`` count every point of the
unit-stress table (72,448 for the built-in frame). Formed and then counted, each block's
stress (n_samples x n_points float64) is written by the superposition and read back by the
rainflow scan; most of it is never needed again, because the counter keeps only the
turning points. A :class:`SuperposedStress` is a force block and the table that describes
that stress block; ``StreamingRainflow.push_source`` counts it with
:func:`superposed_reversals`, one compiled pass per tile of points which superposes a
sample (``tensor_invariants.tile_measure``, the stress node's superposition, or for
plane-stress signed von Mises its operations point by point, ``channel_sum``) and at once
finds the tile's reversals in it (``bogie_fatigue._kernel.row_events`` / ``reversal`` and
``list_events``, the counter's own scan), so only the turning points leave the tile.
The arithmetic is that of superposing and then pushing, operation for operation: the
counts, residues and damages are the same bits (test/test_stress_superposed_rainflow.py).

``precision="float32"`` is the whole frame's *screening* map, not the live path: a tile of
plane-stress points under signed von Mises is superposed and measured in float32 (its unit
tensors and the forces rounded to float32, ``fma`` and the measure in float32, 8 lanes per
256-bit vector, 16 where the CPU has AVX-512) and its reversals found in float32; the events'
values, widened to float64 exactly, are counted and their damage summed in float64, as ever.
Other tiles and measures stay float64. Its rows are within float32 round-off of the float64
stress (a relative 1e-6 on the built-in frame), its counts are those of pushing its own rows
bit for bit, and damages move from the float64 ones by what bench_whole_frame prints; the
live hotspots and their ledger keep float64.
"""
from __future__ import annotations

import numba
import numpy as np
from bogie_fatigue._kernel import list_events, reversal, row_events, row_marks
from numba import types
from numba.extending import intrinsic, overload
from numba.np.unsafe.ndarray import to_fixed_tuple

from .superposition import TENSOR_MEASURES
from .tensor_invariants import MEASURE_CODES, SIGNED_VON_MISES, TILE_POINTS, _scaled_measure, channel_sum, \
    plane_signed_measure, start_tile, superposed_measure_by_component, tile_measure, tile_scratch


#: Arithmetic of a :class:`SuperposedStress`'s plane-stress signed von Mises tiles: ``float64``,
#: the same bits as forming the block (the live graph's, the hotspots' and their ledger's), or
#: ``float32``, the whole frame's screening map (see :func:`superposed_reversals`).
PRECISIONS = ("float64", "float32")


class SuperposedStress:
    """The stress block [Pa] (n_samples, n_points) of ``measure`` under ``forces_n`` [N]
    (n_samples, n_channels, checked by the caller: ``UnitStressTable.superpose``'s rules) on
    ``table``, not formed: a stress source for ``StreamingRainflow.push_source`` (a tensor
    measure only; the thesis's scalar sum is a plain matrix product, formed as it is)."""

    def __init__(self, table, forces_n: np.ndarray, measure: str, threads: int | None = None,
                 precision: str = "float64"):
        if measure not in TENSOR_MEASURES:
            raise ValueError(f"measure: {measure!r} is not one of {list(TENSOR_MEASURES)}")
        self.table = table
        forces_n = np.ascontiguousarray(forces_n, dtype=np.float64)
        # a bag's forces are read-only views of the message: copied (a few kB), so the kernel has
        # one compiled version (a read-only array is another type to numba: a second compilation
        # of the whole kernel, seconds, on the first block of a process without a warm cache)
        self.forces_n = forces_n if forces_n.flags.writeable else forces_n.copy()
        self.measure = measure
        if precision not in PRECISIONS:
            raise ValueError(f"precision: {precision!r} is not one of {PRECISIONS}")
        self.precision = precision
        self.threads = threads
        self.shape = (self.forces_n.shape[0], table.n_points)

    def array(self) -> np.ndarray:
        """The block itself (``UnitStressTable.superpose``; in float32 the scan's rows, one by one)."""
        if self.precision == "float64":
            return self.table.superpose(self.forces_n, self.measure, self.threads)
        return np.array([self._row(s) for s in range(self.shape[0])]).reshape(self.shape)

    def first_row(self) -> np.ndarray:
        """Row 0 of the block."""
        if self.precision == "float64":
            return superposed_measure_by_component(self.table._by_component, self.forces_n[:1], self.measure, 1)[0]
        return self._row(0)

    def _row(self, s) -> np.ndarray:
        """Row ``s`` as the scan computes it: the last row of a scan of that row alone."""
        n = self.shape[1]
        row, none = np.full(n, np.nan), np.zeros(0, dtype=np.int64)
        self._scan(self.forces_n[s:s + 1], 0, n, np.zeros(n), np.zeros(n, dtype=np.int64), np.zeros(n), none,
                   np.zeros(0), row, np.zeros(1))
        return row

    def scan(self, first, c0, c1, prev_row, dirn, dscr, ev_at, ev_val, last_row, abs_max) -> int:
        """The events of the points c0..c1-1 in rows ``first``.. (see :func:`superposed_reversals`)."""
        return self._scan(self.forces_n[first:], c0, c1, prev_row, dirn, dscr, ev_at, ev_val, last_row, abs_max)

    def _scan(self, forces, *arrays) -> int:
        unit = self.table._by_component
        return superposed_reversals(unit, forces, MEASURE_CODES[self.measure], (0,) * unit.shape[0],
                                    self.precision == "float32", *arrays)


#: Points per tile of the plane-stress signed von Mises loop. What a tile costs besides its loops
#: (its set-up per block, each row's loop set-up) falls with its width, while its unit tensors (3
#: components x 6 channels x 256 points x 8 bytes, 37 kB) and rows stay in L1 and L2 as the
#: samples go by. Scan per point-sample against 128 points (interleaved, load 4-6): 64 points
#: 0.94x, 256 1.02-1.09x, 512 1.06-1.10x.
PLANE_TILE_POINTS = 256
#: Rows of a plane-stress tile computed before their events are listed (``_plane_signed_rows``):
#: the listing reads the rows' flags well after the loop stored them (a load of flags still in
#: the store buffer waits for them: read straight after their row, that wait was most of the
#: listing's cost); at 128 points, 8 and 32 rows measured alike.
PLANE_CHUNK_ROWS = 16


@intrinsic
def _wide_vectors_for_float32(typingctx, array):
    """In a function over a float32 ``array``: let LLVM vectorise it 512 bits wide (the function
    attribute ``"prefer-vector-width"="512"``; LLVM prefers 256 bits by default, even on CPUs
    with AVX-512). numba compiles for the CPU it runs on, so the float32 screening kernel gets
    16 lanes where the CPU has AVX-512 and 8 with AVX2 only; float64 functions are left alone
    (at 8 float64 lanes the whole loop measured 0.9-1.04x, see the README)."""
    wide = array.dtype == types.float32

    def codegen(context, builder, signature, args):
        if wide:       # a string attribute, which llvmlite's checked ``add`` does not know
            set.add(builder.function.attributes, '"prefer-vector-width"="512"')
        return context.get_dummy_value()
    return types.none(array), codegen


def _nan_mark(x):
    """Whether ``x`` is NaN, in compiled code: as a byte widened to int64 for float64 (the code
    the float64 loop was tuned with), as a bool for float32 (a 64-bit value in the loop would
    halve its float32 lanes)."""
    raise NotImplementedError("compiled code only")


@overload(_nan_mark, inline="always")
def _nan_mark_of(x):
    if x == types.float32:
        return lambda x: x != x
    return lambda x: np.uint8(x != x)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def superposed_reversals(unit, forces, code, channels, single, c0, c1, prev_row, dirn, dscr, ev_at, ev_val,
                         last_row, abs_max):
    """``bogie_fatigue._kernel.scan_reversals`` of the stress block measure ``code`` of
    ``forces @ unit`` (``unit`` component-major, as ``_superposed_measure`` takes it;
    ``channels``: a tuple as long as the channels, whose length the kernel is compiled for) for the points
    ``c0 <= j < c1``, without forming the block.

    Per tile of points and per sample: the tile's row of stress, then its events against the
    previous row. A tile of plane-stress points under signed von Mises (every point of the
    built-in frame) runs :func:`_plane_signed_rows`; any other, ``tile_measure`` and then
    ``row_events`` row by row (the two rows swap buffers). Events are listed tile by tile, row
    by row (time order per point, all the counter needs), in the format of ``scan_reversals``.
    Also writes the points' last row to ``last_row`` and the largest |stress| to
    ``abs_max[0]``. Returns the number of events (those beyond the buffers' size are
    counted, not stored: the caller grows them and runs the scan again), or -1 if a stress
    is NaN or infinite. Reads and writes only the points c0..c1-1 of the per-point arrays.
    ``single``: the plane-stress signed von Mises tiles in float32 (the screening map, see
    the module docstring; the others as without it).
    """
    n = forces.shape[0]
    plane = code == SIGNED_VON_MISES
    width = PLANE_TILE_POINTS if plane else TILE_POINTS
    tile = tile_scratch(unit.shape[0])
    nc = unit.shape[0]
    forces32 = forces.astype(np.float32)
    prev32, ds32 = np.empty(width, dtype=np.float32), np.empty(width, dtype=np.float32)
    flags = row_marks(width)
    prev, row = np.empty(width), np.empty(width)
    peak = np.empty(width)
    for c in range(c0, c1):
        dscr[c] = dirn[c]
    nev = 0
    top = 0.0
    for t0 in range(c0, c1, width):
        w = min(c1, t0 + width) - t0
        n_active = start_tile(unit, t0, w, tile)
        comps = tile[2]
        ds = dscr[t0:t0 + w]
        if plane and n_active == 3 and comps[0] == 0 and comps[1] == 1 and comps[2] == 3 and single:
            for jj in range(w):
                prev32[jj], ds32[jj] = prev_row[t0 + jj], ds[jj]
            nev, tile_top = _plane_signed_rows(tile[1][:3 * nc, :w].astype(np.float32), forces32, channels, w, t0,
                                               prev32, ds32, ev_at, ev_val, nev)
            if nev < 0:
                return -1
            for jj in range(w):
                last_row[t0 + jj], ds[jj] = prev32[jj], ds32[jj]
            top = max(top, tile_top)
            continue
        if plane and n_active == 3 and comps[0] == 0 and comps[1] == 1 and comps[2] == 3:
            for jj in range(w):
                prev[jj] = prev_row[t0 + jj]
            nev, tile_top = _plane_signed_rows(tile[1], forces, channels, w, t0, prev, ds, ev_at, ev_val, nev)
            if nev < 0:
                return -1
            for jj in range(w):
                last_row[t0 + jj] = prev[jj]
            top = max(top, tile_top)
            continue
        flags[:] = 0
        for jj in range(w):
            prev[jj] = prev_row[t0 + jj]
            peak[jj] = 0.0
        for s in range(n):
            tile_measure(tile, n_active, forces[s], w, code, row)
            nev = row_events(row[:w], prev[:w], ds, (s << 32) + t0, flags, ev_at, ev_val, nev, peak)
            if nev < 0:
                return -1
            prev, row = row, prev
        for jj in range(w):
            last_row[t0 + jj] = prev[jj]
            top = max(top, peak[jj])
    abs_max[0] = top
    return nev


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _plane_signed_rows(ut, forces, channels, w, t0, prev, ds, ev_at, ev_val, nev):
    """The rows of a plane-stress tile under signed von Mises (``start_tile``'s ``ut``: rows of
    sxx, syy, txy per channel) and their events; ``prev[:w]`` holds the row before them on
    entry and their last row on return. In the precision of ``ut``, ``forces``, ``prev`` and
    ``ds`` (float64, or all float32: the screening kernel, compiled apart, 512-bit vectors
    where the CPU has them, :func:`_wide_vectors_for_float32`). Returns (event count, largest |stress| of the rows),
    the count -1 if a stress is NaN or infinite.

    PLANE_CHUNK_ROWS rows at a time, each in one branch-free loop over the points that
    superposes (``channel_sum``, the forces as a tuple), measures (``_plane_signed_von_mises``)
    and decides the reversal (``reversal``) into the chunk's rows and flags: the operations of
    ``tile_measure`` and ``row_events``, so the same bits, but the sums never leave the
    registers. The few points outside the fast form's range (NaN there, no event) are measured
    by the careful route after their row's loop, as ``tile_measure`` does, and tested again.
    Then the chunk's events are listed row by row (``list_events``).

    The largest |stress| is not tracked per sample: it is the largest magnitude among the first
    row, the last row and the events' values from the second row on (each an exact stress of
    these rows). Let a point's maximum M be reached last at a row that is neither the first nor
    the last: the next row is lower. Unless the direction there is falling, that fall is an
    event whose value is M. If it is falling, nothing has risen since the last event, a fall;
    had that event's value been in these rows it would exceed M, so none of the rows up to M
    rises and the first row is M. Likewise the minimum.
    """
    _wide_vectors_for_float32(ut)
    nc = len(channels)
    n = forces.shape[0]
    cap = ev_at.size
    top = 0.0
    if n == 0:
        return nev, top
    # the chunk's rows after prev, and their flags (0 past w): allocated here, a few hundred ns per
    # tile, so that the compiler knows them apart from the arguments and the loop needs no checks
    chunk = np.empty((PLANE_CHUNK_ROWS + 1, w), dtype=ut.dtype)
    marks = np.zeros((PLANE_CHUNK_ROWS, -(-w // 64) * 64), dtype=np.uint8)
    chunk[0, :] = prev[:w]
    after_first = -1
    for s0 in range(0, n, PLANE_CHUNK_ROWS):
        rows = min(PLANE_CHUNK_ROWS, n - s0)
        for r in range(rows):
            f = to_fixed_tuple(forces[s0 + r], len(channels))
            bad = False
            for jj in range(w):            # branch-free: vectorised (2-D indexing: a row view is not)
                x = plane_signed_measure(channel_sum(ut, 0, f, jj), channel_sum(ut, nc, f, jj),
                                         channel_sum(ut, 2 * nc, f, jj))
                marks[r, jj], ds[jj] = reversal(x, chunk[r, jj], ds[jj])
                bad |= _nan_mark(x)
                chunk[r + 1, jj] = x
            for jj in range(w if bad else 0):
                if chunk[r + 1, jj] != chunk[r + 1, jj]:
                    chunk[r + 1, jj] = _scaled_measure(SIGNED_VON_MISES, np.float64(channel_sum(ut, 0, f, jj)),
                                                       np.float64(channel_sum(ut, nc, f, jj)), 0.0,
                                                       np.float64(channel_sum(ut, 2 * nc, f, jj)), 0.0, 0.0)
                    x = chunk[r + 1, jj]
                    if (x - x) != 0.0:
                        return -1, top
                    marks[r, jj], ds[jj] = reversal(x, chunk[r, jj], ds[jj])
        if s0 == 0:
            for jj in range(w):
                top = max(top, abs(chunk[1, jj]))
        for r in range(rows):
            nev = list_events(marks[r], w, chunk[r], ((s0 + r) << 32) + t0, ev_at, ev_val, nev)
            if s0 + r == 0:
                after_first = nev
        for jj in range(w):
            chunk[0, jj] = chunk[rows, jj]
    for k in range(after_first, min(nev, cap)):
        top = max(top, abs(ev_val[k]))
    for jj in range(w):
        prev[jj] = chunk[0, jj]
        top = max(top, abs(chunk[0, jj]))
    return nev, top
