"""Damage of the open rainflow residue (half cycles), recomputed only where the residue changed.

``StreamingRainflow.damage_with_residue`` adds to the closed-cycle damage the residue's
consecutive ranges counted as half cycles (ASTM E1049-85 5.4.4 step 6; ``_kernel.residue_damage``).
A fatigue state asks for it after every block: with 1,000 hotspots and residues of tens of
points that is tens of thousands of S-N evaluations per state, more than the block's own
count (bench/bench_graph.py, "Work per block"). Between two states a residue only changes at
its end (points are popped and pushed there), so :class:`ResidueDamage` keeps, per channel,
the residue points it last saw and the compensated sum before each of their half cycles,
finds the first point that differs and sums from there. The terms and their order are those
of ``_kernel.residue_damage``, so the result is the same to the bit (tested).
"""
from __future__ import annotations

import numpy as np
from numba import njit

from ._kernel import _neumaier, cycle_damage


@njit(cache=True, nogil=True, error_model="numpy")
def residue_damage_from_seen(pool_v, offset, plen, top_v, m, seen_v, seen_s, seen_c, seen_len, out):
    """``_kernel.residue_damage`` of every channel into ``out``, reusing the sums before the
    half cycles of the residue points that are as last seen (``seen_*``, same layout as the
    pool; ``seen_s/seen_c[o + j]``: the sum and compensation before half cycle j)."""
    for c in range(plen.size):
        L = plen[c]
        if L < 1:
            seen_len[c] = 0
            out[c] = 0.0
            continue
        base = offset[c]
        n = min(L, seen_len[c])
        k = 0
        while k < n and seen_v[base + k] == pool_v[base + k]:
            k += 1
        # Half cycle j (points j and j + 1, or the last point and the pending top) comes after
        # the half cycles 0..j-1, which use points 0..j only: the sum before it holds for j < k.
        j0 = k - 1 if k >= 1 else 0
        s = seen_s[base + j0] if k >= 1 else 0.0
        comp = seen_c[base + j0] if k >= 1 else 0.0
        for j in range(j0, L):
            a = pool_v[base + j]
            seen_v[base + j] = a
            seen_s[base + j] = s
            seen_c[base + j] = comp
            b = pool_v[base + j + 1] if j + 1 < L else top_v[c]
            s, comp = _neumaier(s, comp, cycle_damage(abs(a - b), 0.5 * (a + b), 0.5, m))
        seen_len[c] = L
        out[c] = s + comp


class ResidueDamage:
    """The residue damage of a StreamingRainflow's state, kept between calls (module docstring)."""

    def __init__(self) -> None:
        self._offset = None   # the pool layout the kept points belong to
        self._model = None

    def __call__(self, pool_v, offset, plen, top_v, m) -> np.ndarray:
        """Residue damage per channel [-] of the counting state (pool, offsets, lengths, tops)
        under the kernel model ``m``."""
        if self._model is not m or self._offset is None or self._offset.shape != offset.shape \
                or self._seen_v.size != pool_v.size or not np.array_equal(self._offset, offset):
            self._offset, self._model = offset.copy(), m   # a new layout (the pool grew) or model: start over
            self._seen_v, self._seen_s, self._seen_c = (np.zeros(pool_v.size) for _ in range(3))
            self._seen_len = np.zeros(plen.size, dtype=np.int64)
        out = np.empty(plen.size)
        residue_damage_from_seen(pool_v, offset, plen, top_v, m, self._seen_v, self._seen_s, self._seen_c,
                                 self._seen_len, out)
        return out
