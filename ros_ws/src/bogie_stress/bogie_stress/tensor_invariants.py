"""Invariants of symmetric stress tensors, and the fused superposition kernel that forms
the tensors of a force block and reduces them to a measure in one compiled pass.

Tensors are stored as 6 components in the order ``(sxx, syy, szz, txy, tyz, tzx)``
(Nastran's order for solid element stresses), in Pa or any consistent unit.

* von Mises equivalent stress (distortion-energy criterion), Budynas & Nisbett,
  *Shigley's Mechanical Engineering Design*, 10th ed., Sec. 5-5 (distortion energy):
  ``sqrt(((sx-sy)^2 + (sy-sz)^2 + (sz-sx)^2 + 6 (txy^2 + tyz^2 + tzx^2)) / 2)``.
* Principal stresses: closed-form (trigonometric) eigenvalues of a real symmetric 3x3
  matrix, O. K. Smith, "Eigenvalues of a symmetric 3x3 matrix", Commun. ACM 4(4):168,
  1961. With ``q = tr(S)/3``, ``p = sqrt(tr((S - qI)^2)/6)``, ``B = (S - qI)/p`` and
  ``r = det(B)/2`` the roots are ``q + 2p cos(acos(r)/3 + 2 pi k/3)``. The deviator is
  formed before squaring and B normalised before its determinant, so neither a large
  hydrostatic part nor tiny magnitudes cost accuracy; near-double roots fall back to
  LAPACK (see :func:`principal_stresses`).
* Signed von Mises: von Mises with the sign of the principal stress of largest magnitude,
  a common way to give a fatigue cycle counter a sign-carrying equivalent stress (e.g.
  the FKM guideline's and nCode's "signed von Mises"). A tie (``|s1| == |s3|``, e.g. pure
  shear) takes the positive (tensile) sign, the conservative choice for fatigue.
  The sign needs no eigenvalues (see :func:`_sign_by_inertia`): with ``s1 >= s2 >= s3`` and
  ``t = tr(S) = s1 + s2 + s3``, ``|s1| >= |s3|`` iff ``s1 + s3 >= 0`` iff ``s2 <= t``
  (for ``s1 > s3``), and whether ``s2`` lies below ``t`` is a count of eigenvalues below
  a shift, which the signs of three determinants give (Sylvester's law of inertia). For
  plane stress it is the sign of ``sx + sy`` (see :func:`_plane_signed_von_mises`).
* Range: the fast forms square the components (von Mises, Smith's p) and cube them (the
  minors of the sign). Far outside any stress in Pa, below ``2^-300`` or above ``2^300``,
  those products underflow (to subnormals or zero: a tensor of 1e-162 Pa components had von
  Mises 0, its sign undecided or wrong) or overflow. Every measure is positively homogeneous
  of degree one, so such tensors are scaled by a power of two to unit size (exact), measured
  and scaled back: each measure is as accurate there as anywhere (see :func:`_principal`).
"""
from __future__ import annotations

import math

import numba
import numpy as np
from bogie_common.channel_threads import ChannelPool
from llvmlite import ir
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic, overload
from numba.np.unsafe.ndarray import to_fixed_tuple

#: Component order of the last axis of every tensor array in this package.
COMPONENTS = ("sxx", "syy", "szz", "txy", "tyz", "tzx")


#: Codes of the measures of :func:`superposed_measure` (compile-time constants of the kernel).
VON_MISES, SIGNED_VON_MISES, MAX_PRINCIPAL = 0, 1, 2
MEASURE_CODES = {"von_mises": VON_MISES, "signed_von_mises": SIGNED_VON_MISES,
                 "max_principal": MAX_PRINCIPAL}

# Leading principal minors D_k of S - tI within this fraction of scale^k (scale: the largest
# |component| of S - tI) count as zero. Their round-off is below ~25 eps scale^k (cofactor
# expansion of products bounded by scale^k), so 1e-12 (~4500 eps) leaves a wide margin.
_MINOR_RTOL = 1e-12
# Sizes (von Mises, Smith's p, the largest entry of S - tI) outside [_RANGE_LO, _RANGE_HI] send
# a tensor to the scaled route: inside, the squares and cubes of the fast forms are normal floats.
_RANGE_LO, _RANGE_HI = 2.0 ** -300, 2.0 ** 300
_ONE_NEWTON = np.ones((1, 1))


def superposed_measure(unit_per_newton: np.ndarray, forces_n: np.ndarray,
                       measure: str, threads: int | None = None) -> np.ndarray:
    """``measure`` (n_samples, n_points) of the tensors ``sum_k F_k(t) u_k`` [Pa].

    ``unit_per_newton`` (n_channels, n_points, 6) is each channel's tensor per newton
    [Pa/N], ``forces_n`` (n_samples, n_channels) [N], ``measure`` a key of
    :data:`MEASURE_CODES`. One compiled pass per sample and tile of points: the 6
    components are summed for the tile and reduced at once, so no (n_samples, n_points, 6)
    array is formed. The points are split into ``threads`` shards (None or 0: every core),
    computed at once on threads (the kernel releases the GIL); every value is the same
    operations in the same order whatever the shard, so the result is bit-identical for
    any count.
    """
    return superposed_measure_by_component(component_major(unit_per_newton), forces_n, measure, threads)


def superposed_measure_by_component(unit_by_component: np.ndarray, forces_n: np.ndarray, measure: str,
                                    threads: int | None = None) -> np.ndarray:
    """``superposed_measure`` with the unit tensors already in the kernel's layout
    (``component_major``: what ``UnitStressTable`` keeps, so a block does not transpose them)."""
    unit = np.ascontiguousarray(unit_by_component, dtype=float)
    forces = np.ascontiguousarray(forces_n, dtype=float)
    out = np.empty((forces.shape[0], unit.shape[2]))
    code = MEASURE_CODES[measure]
    # a bag's or a raw message's forces are read-only views: copied (a few kB), so the kernel has one
    # compiled version (a read-only array is another type to numba: a second compilation, seconds)
    forces = forces if forces.flags.writeable else forces.copy()
    channels = (0,) * unit.shape[0]
    pool = ChannelPool(threads)
    pool.run(lambda shard: _superposed_measure(unit, forces, channels, code, out, *shard),
             pool.shards(unit.shape[2]), out.size)
    return out


def component_major(unit_per_newton: np.ndarray) -> np.ndarray:
    """(n_channels, 6, n_points) contiguous copy of unit tensors (n_channels, n_points, 6): the
    kernel's layout, in which a tile of points of one component is contiguous."""
    return np.ascontiguousarray(np.moveaxis(np.asarray(unit_per_newton, dtype=float), 2, 1))


def _measure_of_tensors(tensors: np.ndarray, code: int) -> np.ndarray:
    """Measure ``code`` of tensors shaped (..., 6): the kernel with one unit-force channel."""
    t = np.asarray(tensors, dtype=float)
    out = np.empty((1, t.size // 6))
    _superposed_measure(component_major(t.reshape(1, -1, 6)), _ONE_NEWTON, (0,), code, out, 0, out.shape[1])
    return out.reshape(t.shape[:-1])


def von_mises(tensors: np.ndarray) -> np.ndarray:
    """Von Mises stress of tensors shaped (..., 6); returns shape (...)."""
    return _measure_of_tensors(tensors, VON_MISES)


def max_principal(tensors: np.ndarray) -> np.ndarray:
    """Largest principal stress of tensors shaped (..., 6); returns shape (...)."""
    return _measure_of_tensors(tensors, MAX_PRINCIPAL)


def signed_von_mises(tensors: np.ndarray) -> np.ndarray:
    """Von Mises stress signed like the principal stress of largest magnitude (tie: +)."""
    return _measure_of_tensors(tensors, SIGNED_VON_MISES)


def principal_stresses(tensors: np.ndarray) -> np.ndarray:
    """Principal stresses of tensors shaped (..., 6), sorted descending: shape (..., 3).

    Closed form (Smith 1961) where the roots are apart; near a double root the arccos
    amplifies round-off to ~sqrt(machine epsilon), so tensors whose closest pair of
    roots lies within 1e-3 p are recomputed with LAPACK (eigvalsh, dsyevd). The result
    is then accurate to ~1e-12 of the deviatoric size p everywhere.
    """
    t = np.ascontiguousarray(tensors, dtype=float)
    flat = t.reshape(-1, 6)
    result = np.empty((flat.shape[0], 3))
    _principal_stresses(flat, result)
    return result.reshape(t.shape[:-1] + (3,))


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _principal_stresses(tensors, out):
    for i in range(tensors.shape[0]):
        out[i, 0], out[i, 1], out[i, 2] = _principal(tensors[i, 0], tensors[i, 1], tensors[i, 2],
                                                     tensors[i, 3], tensors[i, 4], tensors[i, 5])


@intrinsic
def fma(typingctx, a, b, c):
    """``a * b + c`` rounded once (IEEE 754 fusedMultiplyAdd; LLVM ``llvm.fma``: one vfmadd on a CPU
    with FMA, a correctly rounded library call on one without, so the bits are the same on both).
    The superposition's sums are chains of it: half the instructions of a multiply and an add,
    and one rounding less per channel. In float64, or in float32 when all three are float32
    (the whole frame's screening kernel, ``superposed_rainflow``)."""
    single = all(a_ == types.float32 for a_ in (a, b, c))
    kind, name = (types.float32, "llvm.fma.f32") if single else (types.float64, "llvm.fma.f64")

    def codegen(context, builder, signature, args):
        f = ir.FloatType() if single else ir.DoubleType()
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(f, [f, f, f]), name)
        return builder.call(fn, args)
    return kind(kind, kind, kind), codegen


#: Points per tile of the superposition kernel. Each loop over a tile has a fixed cost (its
#: set-up, the vector loop's remainder), paid per sample: 512 points make it small beside the
#: loop (tile_measure per point-sample, built-in frame, under load: 9.3 ns at 128 points, 7.8
#: at 512, 7.5 at 1024), while the tile's unit tensors (6 channels x 3 plane-stress
#: components: 72 kB) and sums stay in L2.
TILE_POINTS = 512


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _superposed_measure(unit, forces, channels, code, out, j0, j1):
    """out[i, j] = measure ``code`` of sum_k forces[i, k] unit[k, :, j] for the points
    ``j0 <= j < j1`` (see superposed_measure; ``unit`` component-major (n_channels, 6, n_points);
    ``channels`` a tuple as long as the channels, whose length the kernel is compiled for), tile
    by tile of TILE_POINTS points: a plane-stress tile under signed von Mises (every hotspot of
    a shell frame) by :func:`_plane_signed_tile`, any other sample by sample
    (:func:`tile_measure`): the same bits either way."""
    tile = tile_scratch(unit.shape[0])
    for t0 in range(j0, j1, TILE_POINTS):
        w = min(j1, t0 + TILE_POINTS) - t0
        n_active = start_tile(unit, t0, w, tile)
        comps = tile[2]
        if code == SIGNED_VON_MISES and n_active == 3 and comps[0] == 0 and comps[1] == 1 and comps[2] == 3:
            _plane_signed_tile(tile[1], forces, channels, w, t0, out)
            continue
        for i in range(out.shape[0]):
            tile_measure(tile, n_active, forces[i], w, code, out[i, t0:t0 + w])


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _plane_signed_tile(ut, forces, channels, w, t0, out):
    """out[i, t0 + jj] (jj < w, every sample i) = signed von Mises of a plane-stress tile
    (``start_tile``'s ``ut``: rows of sxx, syy, txy per channel): the operations of
    :func:`tile_measure` point by point (``channel_sum`` with the forces as a tuple,
    ``_plane_signed_von_mises``), so the same bits, in one branch-free loop per sample whose
    sums never leave the registers (``tile_measure`` stores and reloads them once per
    channel pair). Points outside the fast form's range (NaN there) are measured by the careful
    route after their row's loop (``_scaled_measure``), as in ``tile_measure``. The loop of
    the whole-frame scan (``superposed_rainflow._plane_signed_rows``) without its reversal test."""
    nc = len(channels)
    for i in range(forces.shape[0]):
        f = to_fixed_tuple(forces[i], len(channels))
        bad = np.uint8(0)
        for jj in range(w):            # branch-free: vectorised (2-D indexing: a row view is not)
            x = _plane_signed_von_mises(channel_sum(ut, 0, f, jj), channel_sum(ut, nc, f, jj),
                                        channel_sum(ut, 2 * nc, f, jj))
            bad |= np.uint8(x != x)
            out[i, t0 + jj] = x
        for jj in range(w if bad else 0):
            if out[i, t0 + jj] != out[i, t0 + jj]:
                out[i, t0 + jj] = _scaled_measure(SIGNED_VON_MISES, channel_sum(ut, 0, f, jj),
                                                  channel_sum(ut, nc, f, jj), 0.0, channel_sum(ut, 2 * nc, f, jj),
                                                  0.0, 0.0)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def tile_scratch(n_channels):
    """Working memory of :func:`start_tile` / :func:`tile_measure`: the 6 component sums of a
    tile, its unit tensors of the non-zero components (row a * n_channels + k: component
    ``comps[a]`` of channel k) and those components."""
    return (np.zeros((6, TILE_POINTS)), np.empty((6 * n_channels, TILE_POINTS + _ROW_PAD)), np.empty(6, dtype=np.int64))


# Padding of the rows of a tile's unit tensors: rows a multiple of 4 kB apart fall in one set of
# the L1 cache (and alias in the store buffer), so the 3 x 6 rows a point reads would evict
# each other; one cache line more sets them apart.
_ROW_PAD = 8


@numba.njit(cache=True, nogil=True, error_model="numpy")
def start_tile(unit, t0, w, tile):
    """Before :func:`tile_measure` on the points ``t0 .. t0 + w - 1``: the components that are
    non-zero under some channel there (plane stress: szz, tyz, tzx are zero at every shell
    point) and their unit tensors copied to ``tile`` (:func:`tile_scratch`), the others'
    sums set to 0.0; returns how many are non-zero."""
    acc, ut, comps = tile
    n_channels = unit.shape[0]
    n_active = 0
    for c in range(6):
        if np.any(unit[:, c, t0:t0 + w] != 0.0):
            for k in range(n_channels):
                ut[n_active * n_channels + k, :w] = unit[k, c, t0:t0 + w]
            comps[n_active] = c
            n_active += 1
        else:
            acc[c, :w] = 0.0
    return n_active


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def channel_sum(ut, r, forces, jj):
    """Component ``r // n`` of point ``jj`` of a tile (``start_tile``'s rows ``r .. r + n - 1``)
    under ``forces``, a tuple of the n channels' forces (its length a compile-time constant, so
    this loop is unrolled and a loop over points around it is vectorised): the operations of
    :func:`tile_measure`'s sums, point by point."""
    acc = forces[0] * ut[r, jj]
    for k in range(1, len(forces)):
        acc = fma(forces[k], ut[r + k, jj], acc)
    return acc


@numba.njit(cache=True, nogil=True, error_model="numpy")
def tile_measure(tile, n_active, forces, w, code, row):
    """row[jj] = measure ``code`` of sum_k forces[k] unit[k, :, t0 + jj], jj < w: one sample
    (``forces`` its channels) of the tile ``start_tile`` prepared.

    The tile's non-zero components are summed over the channels (:func:`channel_sum`'s
    operations: the first channel's product, then one :func:`fma` per channel, in channel
    order; two channels per pass over the sum; a zero component is not summed, its sum is
    0.0), then reduced to the measure; both loops run along the points, contiguous and branch-free, so the compiler
    vectorises them (Smith's form needs arccos and cos, which it does not). The arrays are
    indexed in place, never sliced: a view per loop and call cost more than the loop over a
    tile. Plane stress (szz, tyz, tzx zero at every point of the tile, as at every shell
    point) has signed von Mises in closed form (:func:`_plane_signed_von_mises`). The
    fast forms give NaN where they are doubtful (the determinant sign undecided; Smith's
    largest root near a double root) and those few tensors are then recomputed by the
    principal-stress route (Smith, LAPACK near a double root), as are tensors whose size is
    out of the fast forms' range (see ``_RANGE_LO``; zero tensors too), on the tensor scaled
    to unit size (``_scaled_measure``). NaN is a safe mark: a tensor with a NaN component (the
    table's callers check forces finite) comes out NaN from that route too. The whole-frame
    kernel (``bogie_stress.superposed_rainflow``) and :func:`_superposed_measure` both call
    this, so their stresses are the same bits.
    """
    acc, ut, comps = tile
    n_channels = forces.size
    plane = True
    for a in range(n_active):   # two channels per pass over the sum: half its loads and stores
        c, r = comps[a], a * n_channels
        plane &= (c != 2) & (c != 4) & (c != 5)
        f = forces[0]
        if n_channels == 1:
            for jj in range(w):
                acc[c, jj] = f * ut[r, jj]
            continue
        g = forces[1]
        for jj in range(w):
            acc[c, jj] = fma(g, ut[r + 1, jj], f * ut[r, jj])
        for k in range(2, n_channels - 1, 2):
            f, g = forces[k], forces[k + 1]
            for jj in range(w):
                acc[c, jj] = fma(g, ut[r + k + 1, jj], fma(f, ut[r + k, jj], acc[c, jj]))
        if n_channels % 2:
            f = forces[n_channels - 1]
            for jj in range(w):
                acc[c, jj] = fma(f, ut[r + n_channels - 1, jj], acc[c, jj])
    if code == VON_MISES:    # one loop per measure: no test of ``code`` per tensor
        for jj in range(w):
            vm = _von_mises(acc[0, jj], acc[1, jj], acc[2, jj], acc[3, jj], acc[4, jj], acc[5, jj])
            row[jj] = np.nan if (vm < _RANGE_LO) | (vm > _RANGE_HI) else vm
    elif code == SIGNED_VON_MISES and plane:
        for jj in range(w):
            row[jj] = _plane_signed_von_mises(acc[0, jj], acc[1, jj], acc[3, jj])
    elif code == SIGNED_VON_MISES:
        for jj in range(w):
            row[jj] = _fast_signed_von_mises(acc[0, jj], acc[1, jj], acc[2, jj], acc[3, jj], acc[4, jj], acc[5, jj])
    else:
        for jj in range(w):
            q, p, phi = _smith_angle(acc[0, jj], acc[1, jj], acc[2, jj], acc[3, jj], acc[4, jj], acc[5, jj])
            doubtful = _near_double(phi) | (p < _RANGE_LO) | (p > _RANGE_HI)
            row[jj] = np.nan if doubtful else q + 2.0 * p * np.cos(phi)
    doubtful = False
    for jj in range(w):
        doubtful |= np.isnan(row[jj])
    for jj in range(w if doubtful else 0):
        if np.isnan(row[jj]):
            row[jj] = _scaled_measure(code, acc[0, jj], acc[1, jj], acc[2, jj], acc[3, jj], acc[4, jj], acc[5, jj])


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _plane_signed_von_mises(sx, sy, txy):
    """Signed von Mises of a plane-stress tensor (szz = tyz = tzx = 0); NaN out of the fast
    form's range.

    The principal stresses are ``c + r``, ``c - r`` and 0 with ``c = (sx + sy) / 2`` and
    ``r = sqrt(((sx - sy) / 2)^2 + txy^2) >= 0`` (Mohr's circle). The largest magnitude is
    ``|c| + r``: that of ``c + r`` (>= 0) if ``c >= 0``, of ``c - r`` (< 0) if not; at ``c = 0``
    ``|s1| = |s3|``, a tie, which takes +. So the sign is that of ``sx + sy``, + at zero, and
    the computed sum has the exact sum's sign (a rounded sum is 0 only if the exact one is):
    the sign is never doubtful, as the three-determinant test of 3-D tensors can be.
    """
    vm = _von_mises(sx, sy, 0.0, txy, 0.0, 0.0)
    vm = np.nan if (vm < _RANGE_LO) | (vm > _RANGE_HI) else vm
    return vm if sx + sy >= 0.0 else -vm


# The float32 form's range: components and von Mises in [2^-60, 2^60] keep its squares normal.
_RANGE32_LO, _RANGE32_HI = np.float32(2.0 ** -60), np.float32(2.0 ** 60)
_HALF32, _THREE32 = np.float32(0.5), np.float32(3.0)


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _plane_signed_von_mises_float32(sx, sy, txy):
    """:func:`_plane_signed_von_mises` of float32 components, in float32 (every operation
    rounded to float32; NaN out of the float32 form's range ``_RANGE32_LO``): the whole
    frame's screening kernel (``superposed_rainflow``, ``precision="float32"``)."""
    d = sx - sy
    vm = np.sqrt(_HALF32 * (d * d + sy * sy + sx * sx) + _THREE32 * (txy * txy))
    vm = np.float32(np.nan) if (vm < _RANGE32_LO) | (vm > _RANGE32_HI) else vm
    return vm if sx + sy >= np.float32(0.0) else -vm


def plane_signed_measure(sx, sy, txy):
    """Signed von Mises of plane-stress components in their own precision, in compiled code:
    :func:`_plane_signed_von_mises` (float64) or :func:`_plane_signed_von_mises_float32`."""
    raise NotImplementedError("compiled code only")


@overload(plane_signed_measure, inline="always")
def _plane_signed_measure_of(sx, sy, txy):
    if sx == types.float32 and sy == types.float32 and txy == types.float32:
        return lambda sx, sy, txy: _plane_signed_von_mises_float32(sx, sy, txy)
    return lambda sx, sy, txy: _plane_signed_von_mises(sx, sy, txy)


@numba.njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _fast_signed_von_mises(sx, sy, sz, txy, tyz, tzx):
    """Signed von Mises by the sign of inertia; NaN where the sign is doubtful."""
    vm = _von_mises(sx, sy, sz, txy, tyz, tzx)
    sign = _sign_by_inertia(sx, sy, sz, txy, tyz, tzx)
    signed = -vm if (sign < 0.0) & (vm != 0.0) else vm
    return np.nan if sign == 0.0 else signed


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _size_exponent(sx, sy, sz, txy, tyz, tzx):
    """e with the largest |component| in [2^(e-1), 2^e) (0 for a zero, infinite or NaN tensor):
    the components times 2^-e are the tensor at unit size, exactly."""
    m = max(abs(sx), abs(sy), abs(sz), abs(txy), abs(tyz), abs(tzx))
    return math.frexp(m)[1] if 0.0 < m < math.inf else 0


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _scaled_measure(code, sx, sy, sz, txy, tyz, tzx):
    """Measure ``code`` of one tensor by the careful route: scaled to unit size by a power of
    two (exact), von Mises and the principal stresses (:func:`_principal`), scaled back (every
    measure is positively homogeneous of degree one). A tie or a zero von Mises takes +; a
    plane-stress tensor takes the sign of ``sx + sy`` (:func:`_plane_signed_von_mises`)."""
    e = _size_exponent(sx, sy, sz, txy, tyz, tzx)
    sx, sy, sz = math.ldexp(sx, -e), math.ldexp(sy, -e), math.ldexp(sz, -e)
    txy, tyz, tzx = math.ldexp(txy, -e), math.ldexp(tyz, -e), math.ldexp(tzx, -e)
    vm = _von_mises(sx, sy, sz, txy, tyz, tzx)
    if code == VON_MISES:
        return math.ldexp(vm, e)
    if code == SIGNED_VON_MISES and sz == 0.0 and tyz == 0.0 and tzx == 0.0:     # plane stress: exact sign
        return math.ldexp(vm if sx + sy >= 0.0 else -vm, e)
    s1, _, s3 = _principal(sx, sy, sz, txy, tyz, tzx)
    if code == MAX_PRINCIPAL:
        return math.ldexp(s1, e)
    return math.ldexp(-vm if (abs(s1) < abs(s3)) & (vm != 0.0) else vm, e)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _von_mises(sx, sy, sz, txy, tyz, tzx):
    return np.sqrt(0.5 * ((sx - sy) ** 2 + (sy - sz) ** 2 + (sz - sx) ** 2)
                   + 3.0 * (txy * txy + tyz * tyz + tzx * tzx))


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _smith_angle(sx, sy, sz, txy, tyz, tzx):
    """(q, p, phi) of Smith's form: the roots are q + 2p cos(phi + 2 pi k/3), phi in [0, pi/3]."""
    q = (sx + sy + sz) / 3.0
    dx, dy, dz = sx - q, sy - q, sz - q
    p = np.sqrt((dx * dx + dy * dy + dz * dz + 2.0 * (txy * txy + tyz * tyz + tzx * tzx)) / 6.0)
    if p > 0.0:  # p = 0: hydrostatic, B = 0 and all roots are q
        bx, by, bz, bxy, byz, bzx = dx / p, dy / p, dz / p, txy / p, tyz / p, tzx / p
        half_det = 0.5 * (bx * (by * bz - byz * byz) - bxy * (bxy * bz - byz * bzx)
                          + bzx * (bxy * byz - by * bzx))
    else:
        half_det = 0.0
    return q, p, np.arccos(min(max(half_det, -1.0), 1.0)) / 3.0


# s1 - s2 = 2 sqrt(3) p sin(pi/3 - phi) and s2 - s3 = 2 sqrt(3) p sin(phi), so the closest
# pair of roots lies within 1e-3 p iff phi or pi/3 - phi is below this angle.
_NEAR_DOUBLE_ANGLE = float(np.arcsin(1e-3 / (2.0 * np.sqrt(3.0))))


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _near_double(phi):
    return min(phi, np.pi / 3.0 - phi) < _NEAR_DOUBLE_ANGLE


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _principal(sx, sy, sz, txy, tyz, tzx):
    """(s1, s2, s3) descending: Smith's closed form, LAPACK where two roots are close; a tensor
    out of the closed form's range (``_RANGE_LO``) is solved at unit size and scaled back."""
    e = _size_exponent(sx, sy, sz, txy, tyz, tzx)
    if -300 < e < 300:
        return _principal_in_range(sx, sy, sz, txy, tyz, tzx)
    s1, s2, s3 = _principal_in_range(math.ldexp(sx, -e), math.ldexp(sy, -e), math.ldexp(sz, -e),
                                     math.ldexp(txy, -e), math.ldexp(tyz, -e), math.ldexp(tzx, -e))
    return math.ldexp(s1, e), math.ldexp(s2, e), math.ldexp(s3, e)


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _principal_in_range(sx, sy, sz, txy, tyz, tzx):
    """:func:`_principal` of a tensor whose size is in the closed form's range."""
    q, p, phi = _smith_angle(sx, sy, sz, txy, tyz, tzx)
    if _near_double(phi):
        matrix = np.empty((3, 3))
        matrix[0, 0], matrix[1, 1], matrix[2, 2] = sx, sy, sz
        matrix[0, 1] = matrix[1, 0] = txy
        matrix[1, 2] = matrix[2, 1] = tyz
        matrix[0, 2] = matrix[2, 0] = tzx
        ascending = np.linalg.eigvalsh(matrix)
        return ascending[2], ascending[1], ascending[0]
    s1 = q + 2.0 * p * np.cos(phi)
    s3 = q + 2.0 * p * np.cos(phi + 2.0 * np.pi / 3.0)
    return s1, 3.0 * q - s1 - s3, s3


@numba.njit(cache=True, nogil=True, error_model="numpy")
def _sign_by_inertia(sx, sy, sz, txy, tyz, tzx):
    """+1.0 if ``|s1| >= |s3|``, -1.0 if not, 0.0 if undecided: three determinants, no eigenvalues.

    With ``s1 >= s2 >= s3``: ``|s1|^2 - |s3|^2 = (s1 - s3)(s1 + s3)``, so (s1 > s3)
    ``|s1| >= |s3|`` iff ``s1 + s3 >= 0`` iff ``s2 <= t`` with ``t = tr(S) = s1 + s2 + s3``.
    ``s2 < t`` iff at least two eigenvalues of S lie below t, i.e. iff ``A = S - tI`` has
    at least two negative eigenvalues. By Sylvester's law of inertia (A = L D L^T with
    pivots D_k / D_(k-1)), that number equals the number of sign changes in
    ``(1, D1, D2, D3)``, the leading principal minors of A, when none is zero: Golub & Van
    Loan, *Matrix Computations*, 4th ed., Sec. 8.1 (inertia) and Sec. 8.4 (the Sturm
    sequence count of eigenvalues below a shift). The count is exact whenever each minor's
    computed sign is right, so only a minor within round-off of zero (|D_k| <=
    1e-12 scale^k) is doubtful; the caller then takes the principal-stress route
    (:func:`_principal`). Doubtful are the ties ``s2 = t`` (D3 = 0), also ``s1 = t`` or
    ``s3 = t`` (D3 = 0 too, but the sign is then not necessarily +, e.g. principal stresses
    (1, -1, -3)), pure shear and uniaxial states (D1 = 0). The equivalence needs s1 > s3;
    at s1 = s3 (hydrostatic) von Mises is 0 and the sign is moot.
    """
    a11, a22, a33 = -(sy + sz), -(sz + sx), -(sx + sy)    # S - tI, diagonal
    scale = max(abs(a11), abs(a22), abs(a33), abs(txy), abs(tyz), abs(tzx))
    d1 = a11
    d2 = a11 * a22 - txy * txy
    d3 = (a11 * (a22 * a33 - tyz * tyz) - txy * (txy * a33 - tyz * tzx)
          + tzx * (txy * tyz - a22 * tzx))
    tol = _MINOR_RTOL * scale
    doubtful = ((abs(d1) <= tol) | (abs(d2) <= tol * scale) | (abs(d3) <= tol * scale * scale)
                | (scale < _RANGE_LO) | (scale > _RANGE_HI))     # cubes out of range: undecided
    n1, n2, n3 = d1 < 0.0, d2 < 0.0, d3 < 0.0
    sign = 1.0 if n1 + (n1 != n2) + (n2 != n3) >= 2 else -1.0
    return 0.0 if doubtful else sign
