"""Compiled (numba) core: ASTM E1049-85 rainflow counting and per-cycle Miner damage.

Everything here works on plain arrays so that one compiled kernel serves the batch
counter (:func:`bogie_fatigue.rainflow.count_cycles`), the streaming counter
(:class:`bogie_fatigue.rainflow.StreamingRainflow`), the offline damage table and the
ROS node.  The Python modules ``sn``, ``mean_stress`` and ``damage`` build the numeric
model tuple described below and call the same scalar functions, so that batch and
streaming damage are computed by identical floating-point operations.

Rainflow (ASTM E1049-85 (2011), section 5.4.4)
----------------------------------------------
Per channel the state is a stack of turning points ``p_0 .. p_{L-1}`` (the "pool" segment
of the channel) followed by the *pending* point ``top``: the running extreme of the
current monotone excursion, which is always the last sample seen (a sample extends,
repeats or reverses the excursion; in each case it is the new last point).  The
counting loop of the standard closes the range Y below the top when X = |top - v| >= Y
(v the last stored point).  While an excursion goes on, X only grows, so every cycle
closed with a shorter X is closed with the longer one, in the same order: running the
loop once when the excursion ends (at the reversal, with the old top) closes exactly
the cycles that running it at every sample would.  After each block the loop also runs
with the block's last sample, so the state after any prefix equals the batch state on
that prefix, and streaming and batch agree exactly for any split of the history.

A block is counted in two passes.  ``scan_reversals`` reads it once, tile by tile, and
finds the *events* (a reversal, decided from two consecutive samples and the channel's
direction, or the first move away from the start value) with a branch-free loop that
the compiler vectorises; it also checks that every value is finite, and changes no
state, so that a bad block is refused whole.  ``count_events`` then serves the events in
order (per channel in time order): the counting loop with the turning point as the top,
then the point is stored; closed cycles go to a buffer, whose Miner damage
``add_damage`` computes in vectorised passes (with ``_exp_log``'s exp and log) and adds
to each channel's compensated sum in the same order (``serve_events`` runs both, buffer
after buffer, in one call that holds no GIL).  The work per sample is a few
vector instructions; the work per turning point and per closed cycle is constant
(amortised).  Both passes work on a range of channels and touch nothing of the others,
so ``rainflow.StreamingRainflow`` runs disjoint ranges on threads at once (the kernels
release the GIL), with results independent of the split.

Residue bound.  After the counting loop the stack satisfies ``X < Y`` for its top triple,
and, by induction, for every triple; the ASTM starting-point rule (step 5) also removes
the first point whenever the first range is not larger than the second.  Hence the
ranges of the residue are *strictly decreasing* from the bottom to the top:
``|p_0 - p_1| > |p_1 - p_2| > ... > |p_{L-1} - top| > 0`` (a converging, nested
sequence of peaks and valleys; the diverging part of a history is counted as half
cycles at once).  Its length is therefore bounded by the number of distinct ranges that
fit below the largest range: for a signal quantised to a step q it is at most
``span / q + 1``; for a stationary random load it grows only like the number of record
ranges (logarithmically, typically 10 to 40 points); the worst case is a slowly decaying
free oscillation, which adds one point per half cycle until its amplitude reaches the
float64 resolution of the signal (about ``ln(span / ulp) / (pi * zeta)`` points for a
damping ratio zeta).  No bound holds for arbitrary float input, so the storage grows on
demand (see ``rainflow.StreamingRainflow``) up to an explicit limit ``max_residue``.

Model tuple ``m`` (see ``damage.FatigueModel.kernel_model``)
------------------------------------------------------------
``(ms_code, ms_strength_pa, ms_gamma, compressive_as_zero,
s_knots_pa, log_s_knots, log_n_knots, k_above, k_tail, tail_infinite)``:
mean-stress correction code and parameters, and a piecewise power-law S-N curve in
stress *amplitude* with knots ``s_knots_pa`` (strictly decreasing) at natural-log cycles
``log_n_knots`` (``log_s_knots`` = ln of the knots); above the first knot ln N falls with
inverse slope ``k_above`` (0 clamps N to the first knot's value); below the last knot
life is infinite when ``tail_infinite`` or continues with inverse slope ``k_tail``.
"""
import math

import numpy as np
from bogie_common.channel_threads import _fetch_add, _load_acquire, _store_release, claim, wait_for
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from . import _exp_log

# Mean-stress correction codes (mean_stress.MODELS maps names to these).
MS_NONE = 0
MS_GOODMAN = 1
MS_GERBER = 2
MS_SODERBERG = 3
MS_SWT = 4
MS_MORROW = 5
MS_WALKER = 6

# Channel state (``dirn``): +1 / -1 rising / falling towards the pending point; SINGLE: only
# one distinct value seen so far (the pending point is the start point).  Before the first
# sample there is no state (the caller starts every channel at its first sample).
SINGLE = 0


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _unsigned(i):
    """Index ``i`` (>= 0) as an unsigned integer: numba then skips the negative-index
    wrap-around (a shift, a mask and the array's size per access, which in a loop over many
    arrays is reloaded from the stack each time). Used where an index comes from data (a
    channel, a pool position), which the compiler cannot prove >= 0: 16 % of the counting
    loop's time."""
    return np.uint64(i)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def is_linear(code):
    """Goodman, Soderberg and Morrow: corrections linear in the mean."""
    return code == MS_GOODMAN or code == MS_SODERBERG or code == MS_MORROW


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def linear_correction(sa, sm, strength, compressive_as_zero):
    """sa / (1 - sm / strength) (Goodman: strength Sut, Soderberg: Sy, Morrow: sigma_f'), +inf
    at or beyond the strength; branch-free so that a loop over cycles is vectorised."""
    sm = max(sm, 0.0) if compressive_as_zero else sm
    den = 1.0 - sm / strength
    return sa / den if den > 0.0 else math.inf


@njit(cache=True, nogil=True, error_model="numpy")
def equivalent_amplitude(sa, sm, code, strength, gamma, compressive_as_zero):
    """Fully reversed amplitude equivalent to amplitude ``sa`` at mean ``sm`` [Pa].

    Returns +inf for a cycle whose mean is at or beyond the model's strength (static
    failure: Goodman/Soderberg/Morrow denominator <= 0, Gerber |sm| >= Sut), and 0 for
    SWT/Walker cycles with a non-positive maximum stress (no damage in those models).
    Formulas: see ``mean_stress``.
    """
    if code == MS_NONE:
        return sa
    if is_linear(code):
        return linear_correction(sa, sm, strength, compressive_as_zero)
    if compressive_as_zero and sm < 0.0:
        sm = 0.0
    if code == MS_GERBER:
        r = sm / strength
        den = 1.0 - r * r
        if den <= 0.0:
            return math.inf
        return sa / den
    smax = sm + sa
    if smax <= 0.0:
        return 0.0
    if code == MS_SWT:
        return math.sqrt(smax * sa)
    # Walker
    return smax ** (1.0 - gamma) * sa ** gamma


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def ln_cycles(sar, ls, s_knots, log_s, log_n, k_above, k_tail, tail_infinite):
    """Natural log of the cycles to failure at fully reversed amplitude ``sar`` [Pa], given
    ``ls`` = ``_exp_log.log(sar)`` (taken by the caller, so that a loop over many cycles
    takes all its logarithms in one vectorised pass).

    +inf means infinite life (no damage), -inf immediate failure (``sar`` infinite).
    """
    if sar <= 0.0:
        return math.inf
    if sar == math.inf:
        return -math.inf
    last = s_knots.size - 1
    if sar < s_knots[last]:
        if tail_infinite:
            return math.inf
        return log_n[last] - k_tail * (ls - log_s[last])
    if sar >= s_knots[0]:
        return log_n[0] - k_above * (ls - log_s[0])
    i = 0
    while sar < s_knots[i + 1]:
        i += 1
    t = (ls - log_s[i]) / (log_s[i + 1] - log_s[i])
    return log_n[i] + t * (log_n[i + 1] - log_n[i])


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def log_cycles(sar, s_knots, log_s, log_n, k_above, k_tail, tail_infinite):
    """Natural log of the cycles to failure at fully reversed amplitude ``sar`` [Pa]."""
    return ln_cycles(sar, _exp_log.log(sar), s_knots, log_s, log_n, k_above, k_tail, tail_infinite)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def cycle_damage(rng, mean, count, m):
    """Miner damage ``count / N`` of one counted cycle of stress range ``rng`` at ``mean`` [Pa]
    (0 for infinite life, inf for static failure); ``add_damage`` is the same, vectorised."""
    sar = equivalent_amplitude(0.5 * rng, mean, m[0], m[1], m[2], m[3])
    return count * _exp_log.exp(-log_cycles(sar, m[4], m[5], m[6], m[7], m[8], m[9]))


@njit(cache=True, nogil=True, error_model="numpy")
def equivalent_amplitude_vec(sa, sm, code, strength, gamma, compressive_as_zero, out):
    for i in range(sa.size):
        out[i] = equivalent_amplitude(sa[i], sm[i], code, strength, gamma, compressive_as_zero)


@njit(cache=True, nogil=True, error_model="numpy")
def log_cycles_vec(sar, s_knots, log_s, log_n, k_above, k_tail, tail_infinite, out):
    for i in range(sar.size):
        out[i] = log_cycles(sar[i], s_knots, log_s, log_n, k_above, k_tail, tail_infinite)


@njit(cache=True, nogil=True, error_model="numpy")
def cycle_damage_vec(rng, mean, count, m, out):
    for i in range(rng.size):
        out[i] = cycle_damage(rng[i], mean[i], count[i], m)


@njit(cache=True, nogil=True, error_model="numpy")
def _neumaier(s, c, x):
    """One step of Neumaier's compensated summation: returns the new (sum, compensation).

    An infinite term (static failure) makes the sum inf and leaves the compensation alone
    (the textbook update would turn inf - inf into NaN).
    """
    t = s + x
    if t == math.inf:
        return t, c
    if abs(s) >= abs(x):
        c += (s - t) + x
    else:
        c += (x - t) + s
    return t, c


@intrinsic
def _prefetch(typingctx, array, index):
    """Hint the CPU to fetch ``array.flat[index]`` into the caches ahead of use (LLVM
    ``llvm.prefetch``: read, locality 3, data): the hardware prefetcher alone does not
    follow a tile's rows, which are a row's length apart."""
    def codegen(context, builder, signature, args):
        data = context.make_array(signature.args[0])(context, builder, args[0]).data
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(ir.VoidType(), [i8p, i32, i32, i32]),
                                            "llvm.prefetch.p0i8")
        builder.call(fn, [builder.bitcast(builder.gep(data, [args[1]]), i8p), i32(0), i32(3), i32(1)])
        return context.get_dummy_value()
    return types.void(array, types.intp), codegen


PREFETCH_ROWS = 4     # rows of a tile fetched ahead of the scan
CHANNEL_BITS = (1 << 32) - 1   # an event is row << 32 | channel
TILE_CHANNELS = 1024  # channels scanned together over the rows of a block: their direction and the
                      # previous row stay in L1 while the tile's rows stream through


@intrinsic
def _trailing_zeros(typingctx, word):
    """The number of trailing zero bits of a non-zero uint64 (LLVM ``llvm.cttz``: one tzcnt)."""
    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        fn = cgutils.get_or_insert_function(builder.module, ir.FunctionType(i64, [i64, ir.IntType(1)]),
                                            "llvm.cttz.i64")
        return builder.call(fn, [args[0], ir.Constant(ir.IntType(1), 1)])
    return types.uint64(types.uint64), codegen


@njit(cache=True, nogil=True, error_model="numpy")
def row_marks(width):
    """Scratch of :func:`row_events` / :func:`list_events` for rows of up to ``width`` channels:
    a flag per channel, zeros (also past ``width``, up to a multiple of 64)."""
    return np.zeros(-(-width // 64) * 64, dtype=np.uint8)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def reversal(x, p, d):
    """(event, new direction) of a channel whose sample ``x`` follows ``p`` with direction ``d``
    (+1.0 / -1.0 rising / falling, 0.0 SINGLE): an event is a move against the direction, or
    any move in state SINGLE (see :func:`scan_reversals`). Branch-free, so that a loop over
    channels is vectorised; a NaN ``x`` is no event and keeps ``d``."""
    up = x > p
    down = x < p
    f = (up & (d <= 0.0)) | (down & (d >= 0.0))
    return f, (1.0 if up else -1.0) if f else d


_BYTE_BITS = np.uint64(0x0102040810204080)    # gathers the low bits of 8 bytes into the top byte


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def list_events(flags, w, prev, at, ev_at, ev_val, nev):
    """Append the flagged channels ``j < w`` of a row (``flags``: 0 / 1 per channel, 0 past ``w``
    up to a multiple of 64) to ``ev_at``/``ev_val`` from ``nev`` as ``at + j`` and ``prev[j]``,
    in channel order; returns the new event count (those past the buffers' size counted, not
    stored).

    Per 64 channels the 8 flag words become one 64-bit mask (a multiplication gathers each
    word's 8 flag bits), whose set bits are taken lowest first (``tzcnt``): the work is per
    event and per 64 channels, not per channel."""
    words = flags.view(np.uint64)
    cap = ev_at.size
    for g in range((w + 63) // 64):
        bits = np.uint64(0)
        for k in range(8):
            bits |= ((words[8 * g + k] * _BYTE_BITS) >> np.uint64(56)) << np.uint64(8 * k)
        while bits:
            j = 64 * g + np.int64(_trailing_zeros(bits))
            bits &= bits - np.uint64(1)
            if nev < cap:
                ev_at[_unsigned(nev)] = at + j
                ev_val[_unsigned(nev)] = prev[_unsigned(j)]
            nev += 1
    return nev


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def row_events(row, prev, ds, at, flags, ev_at, ev_val, nev, peak=None):
    """The events of one row of a tile (``row`` after ``prev``, directions ``ds``, updated),
    appended to ``ev_at``/``ev_val`` from ``nev`` as ``at + j`` for channel ``j`` of the tile
    (see :func:`scan_reversals`); returns the new event count, or -1 if the row holds a NaN
    or an infinity.

    A branch-free loop (vectorised by the compiler) sets a flag per channel (:func:`reversal`)
    and updates its direction; the flagged channels are then listed (:func:`list_events`:
    events are rare and unpredictable, a branch per channel would cost more than the loop).
    ``flags`` (:func:`row_marks`): its flags past the row's width must be 0. With ``peak``
    (per channel of the tile), it is raised to each value's magnitude in the same loop (a
    second pass over the row cost 5 % of the scan; meaningful only if the row is finite).
    """
    w = row.size
    hit = np.uint8(0)
    bad = np.uint8(0)
    for j in range(w):                 # branch-free: vectorised
        x = row[j]
        f, ds[j] = reversal(x, prev[j], ds[j])
        flags[j] = f
        hit |= f
        bad |= np.uint8((x - x) != 0.0)
        if peak is not None:           # (compiled away without it)
            peak[j] = max(peak[j], abs(x))
    if bad:
        return -1
    if not hit:
        return nev
    return list_events(flags, w, prev, at, ev_at, ev_val, nev)


@njit(cache=True, nogil=True, error_model="numpy")
def scan_reversals(block, c0, c1, prev_row, dirn, dscr, ev_at, ev_val, abs_max):
    """First pass over channels ``c0..c1-1`` of ``block`` (n_samples, n_channels): find the
    events, check the values, and write their largest magnitude to ``abs_max[0]`` (the
    fatigue monitor's plausibility rule reads it: no second pass over the block).

    The pending point of a channel is always the previous sample (every sample extends,
    repeats or reverses the current excursion), so a reversal at row s is decided from
    rows s and s-1 (``prev_row`` before row 0) and the channel's direction alone,
    independently of the residue.  An *event* is a reversal (the previous sample becomes a
    turning point) or, in state SINGLE, the first sample that differs from the start value.
    Row by row of a tile of TILE_CHANNELS channels, :func:`row_events` flags and lists them
    (also the scan of ``bogie_stress.superposed_rainflow``, which makes each row as it goes).
    Rows are prefetched PREFETCH_ROWS ahead.

    Events are listed tile by tile, row by row (so in time order per channel) as ``ev_at``
    = ``row << 32 | channel`` of the sample after the new turning point (unpacked by
    shifts, not divisions) and ``ev_val`` the turning point's value.  Directions after the
    block go to the scratch ``dscr`` (float: -1, 0, +1) of the channels scanned; ``dirn``
    and everything else are left untouched, so a block can be refused after this pass.
    Only channels c0..c1-1 are read or written (per-channel arrays are indexed by the
    global channel), so disjoint channel ranges can be scanned by threads at once.  Returns the number of
    events (those beyond the buffers' size are counted, not stored: the caller grows the
    buffers and runs the scan again), or -1 at the first row holding a NaN or an infinity.
    """
    n, nc = block.shape
    flags = row_marks(TILE_CHANNELS)
    peak = np.zeros(TILE_CHANNELS, dtype=block.dtype)   # per channel of the tile: no reduction chain
    flat = block.reshape(-1)
    for c in range(c0, c1):
        dscr[c] = dirn[c]
    nev = 0
    top = 0.0
    for t0 in range(c0, c1, TILE_CHANNELS):
        t1 = min(c1, t0 + TILE_CHANNELS)
        w = t1 - t0
        peak[:] = 0.0
        flags[:] = 0                       # past the tile's width too
        ds = dscr[t0:t1]
        for s in range(n):
            if s + PREFETCH_ROWS < n:
                ahead = (s + PREFETCH_ROWS) * nc + t0
                for q in range(0, w, 8):
                    _prefetch(flat, ahead + q)
            prev = prev_row[t0:t1] if s == 0 else block[s - 1, t0:t1]
            row = block[s, t0:t1]
            nev = row_events(row, prev, ds, (s << 32) + t0, flags, ev_at, ev_val, nev, peak)
            if nev < 0:
                return -1
        for j in range(w):
            top = max(top, float(peak[j]))
    abs_max[0] = top
    return nev


@njit(cache=True, nogil=True, error_model="numpy")
def count_events(last_row, last_row_index, first_index, c0, c1, start, nev, ev_at, ev_val, dscr,
                 pool_v, pool_i, offset, cap, plen, top_v, top_i, dirn, v, Y, start_i,
                 counted, maxrng, half_at_start,
                 keep, record, clo_ch, clo_r, clo_m, clo_w, clo_s, clo_i, clo_n):
    """Second pass: serve the events of ``scan_reversals`` of channels ``c0..c1-1`` on a
    block whose row 0 has global index ``first_index``; ``last_row`` is its last row, at
    ``last_row_index``.  Only the state of those channels (and their segments of the pool)
    is read or written, so disjoint channel ranges can be served by threads at once.

    An event's turning point is stored after the counting loop of ASTM E1049-85 5.4.4 ran
    with it as the top: closures are decided when an excursion ends (extending the top
    only lengthens the most recent range X, and the closure test is X >= Y, so the same
    cycles close in the same order as when the loop runs on every sample).  A channel in
    state SINGLE (``plen`` = 0, start point in ``v`` and ``start_i``) stores its start
    point instead.  After the events every channel takes the block's last sample as its
    pending point and runs the loop with it (item q = nev + c - c0 below, nothing stored), so
    that the state after every block equals that of the batch method on everything pushed
    so far.

    With ``keep``, closed cycles are appended to the closure buffer: ``clo_ch`` channel,
    ``clo_r`` range, ``clo_m`` mean, ``clo_w`` count, ``clo_s`` for a start-point half
    cycle the dropped start point, which ``rainflow_combine`` keeps (a full cycle's row
    leaves it as it was: one store less per cycle), with ``record`` also ``clo_i``
    (start index, end index); ``clo_n[0]`` rows used.  Sample indices (``top_i``, ``pool_i``) are tracked
    only when ``record`` is true.  Items are served from ``start``; the return value is
    the item that could not be served (nothing of it done) because its channel's pool is
    full or the closure buffer may not hold its closures (at most ``plen`` of them: each
    removes a stored point): the caller empties the buffer or grows it or the pool and
    resumes there.  All done: ``nev + c1 - c0``.
    ``half_at_start`` False gives the simplified counting of a repeating history
    (ASTM 5.4.5): the starting-point rule is not applied, every closure is a full cycle.
    The loop is written once, inline: a helper taking the state arrays costs, per call,
    more than the loop itself.
    """
    nc = c1 - c0
    last = first_index + last_row_index
    n_clo = clo_n[0]
    for q in range(start, nev + nc):
        is_event = q < nev
        if is_event:
            c = ev_at[_unsigned(q)] & CHANNEL_BITS
            tv = ev_val[_unsigned(q)]
            ti = first_index + (ev_at[_unsigned(q)] >> 32) - 1  # the turning point is the previous sample
            if plen[_unsigned(c)] >= cap[_unsigned(c)]:
                clo_n[0] = n_clo
                return q
        else:
            c = c0 + q - nev
        L = plen[_unsigned(c)]
        if keep and n_clo + L > clo_ch.size:
            clo_n[0] = n_clo
            return q
        if not is_event:
            tv = last_row[_unsigned(c)]
            ti = last
            top_v[_unsigned(c)] = tv
            dirn[_unsigned(c)] = int(dscr[_unsigned(c)])
        base = offset[_unsigned(c)]
        if L == 0:                                 # SINGLE: only the start value seen so far
            if is_event:                           # the start point becomes the first stored point
                pool_v[_unsigned(base)] = v[_unsigned(c)]
                if record:
                    pool_i[_unsigned(base)] = start_i[_unsigned(c)]
                plen[_unsigned(c)] = 1
                Y[_unsigned(c)] = math.inf
            elif record:
                top_i[_unsigned(c)] = start_i[_unsigned(c)]              # a plateau at the start keeps the start index
            continue
        if not is_event and record:
            top_i[_unsigned(c)] = last
        vc = v[_unsigned(c)]                                  # last stored point and the range below it
        yc = Y[_unsigned(c)]
        if abs(tv - vc) >= yc:                     # counting loop: X >= Y closes Y
            n_counted = counted[_unsigned(c)]
            r_max = maxrng[_unsigned(c)]
            while True:
                if L == 2 and half_at_start:       # Y holds the starting point: half cycle, drop it
                    a = pool_v[_unsigned(base)]
                    b = pool_v[_unsigned(base + 1)]
                    w = 0.5
                    pool_v[_unsigned(base)] = b
                    if record:
                        ia = pool_i[_unsigned(base)]
                        ib = pool_i[_unsigned(base + 1)]
                        pool_i[_unsigned(base)] = ib
                    L = 1
                else:                              # full cycle: drop the peak and valley of Y
                    a = pool_v[_unsigned(base + L - 2)]
                    b = pool_v[_unsigned(base + L - 1)]
                    w = 1.0
                    if record:
                        ia = pool_i[_unsigned(base + L - 2)]
                        ib = pool_i[_unsigned(base + L - 1)]
                    L -= 2
                r = abs(a - b)
                n_counted += w
                r_max = max(r_max, r)
                if keep:
                    clo_ch[_unsigned(n_clo)] = c
                    clo_r[_unsigned(n_clo)] = r
                    clo_m[_unsigned(n_clo)] = 0.5 * (a + b)
                    clo_w[_unsigned(n_clo)] = w
                    if w == 0.5:                   # a start point dropped (rainflow_combine keeps it)
                        clo_s[_unsigned(n_clo)] = a
                    if record:
                        clo_i[n_clo, 0] = ia
                        clo_i[n_clo, 1] = ib
                    n_clo += 1
                if L == 0:                         # only in repeated counting: the top is the start again
                    break
                vc = pool_v[_unsigned(base + L - 1)]
                yc = math.inf if L < 2 else abs(vc - pool_v[_unsigned(base + L - 2)])
                if abs(tv - vc) < yc:
                    break
            counted[_unsigned(c)] = n_counted
            maxrng[_unsigned(c)] = r_max
        if L == 0:
            if is_event:                           # ... and becomes the first stored point
                pool_v[_unsigned(base)] = tv
                if record:
                    pool_i[_unsigned(base)] = ti
                L = 1
                yc = math.inf
            else:                                  # ... and the channel is in state SINGLE again
                dirn[_unsigned(c)] = SINGLE
                yc = -1.0
                start_i[_unsigned(c)] = ti
            vc = tv
        elif is_event:                             # store the turning point
            pool_v[_unsigned(base + L)] = tv
            if record:
                pool_i[_unsigned(base + L)] = ti
            yc = abs(tv - vc)
            vc = tv
            L += 1
        v[_unsigned(c)] = vc
        Y[_unsigned(c)] = yc
        plen[_unsigned(c)] = L
    clo_n[0] = n_clo
    return nev + nc


@njit(cache=True, nogil=True, error_model="numpy")
def serve_events(last_row, last_row_index, first_index, c0, c1, start, nev, ev_at, ev_val, dscr,
                 pool_v, pool_i, offset, cap, plen, top_v, top_i, dirn, v, Y, start_i,
                 counted, maxrng, half_at_start,
                 keep, record, clo_ch, clo_r, clo_m, clo_w, clo_s, clo_i, clo_n, damage_here, m, dsum, dcomp):
    """``count_events`` from item ``start``; with ``damage_here`` (closed cycles kept for their
    damage only) every time the closure buffer fills, and at the end, ``add_damage`` of its
    rows, and the counting goes on, all in this one call (no return to the interpreter,
    which would take the GIL that the other shards' threads need).

    Returns the item to go on from, as ``count_events`` does: ``nev + c1 - c0`` when all are
    served; else the caller must take the buffered closures (``clo_n[0]`` rows; 0 with
    ``damage_here``) or grow the channel's pool or the closure buffer, and call again.
    Closed cycles reach ``add_damage`` in the order they close, whatever the buffer's size,
    so the damage is the same bit for bit as with one ``add_damage`` per buffer.
    """
    done = nev + c1 - c0
    q = start
    while True:
        q = count_events(last_row, last_row_index, first_index, c0, c1, q, nev, ev_at, ev_val, dscr,
                         pool_v, pool_i, offset, cap, plen, top_v, top_i, dirn, v, Y, start_i,
                         counted, maxrng, half_at_start,
                         keep, record, clo_ch, clo_r, clo_m, clo_w, clo_s, clo_i, clo_n)
        if not damage_here:
            return q
        add_damage(clo_ch, clo_r, clo_m, clo_w, clo_n[0], m, dsum, dcomp)
        clo_n[0] = 0
        if q == done:
            return q
        c = ev_at[q] & CHANNEL_BITS if q < nev else c0 + q - nev
        if (q < nev and plen[c] >= cap[c]) or plen[c] > clo_ch.size:   # room needed: the caller's job
            return q


# ``count_block``: its phases (bits) and its verdicts on a scanned block.
SCAN, COUNT = 1, 2
ACCEPTED, NOT_FINITE, ABOVE_BOUND, EVENTS_OVERFLOW, UNFINISHED = 0, 1, 2, 3, 4
# ``count_block``'s counters shared by the threads of one call: scans claimed, scans done, counts
# claimed, counts done, and the scan's verdict + 1 (0 until the last scan is done).
SCANS_CLAIMED, SCANS_DONE, COUNTS_CLAIMED, COUNTS_DONE, VERDICT = 0, 1, 2, 3, 4
SHARED_COUNTERS = 5


@njit(cache=True, nogil=True, error_model="numpy")
def block_verdict(nev, peak, ev_capacity, prev_row, start, max_abs):
    """The verdict of ``count_block``'s scans of every shard: NOT_FINITE if one found a NaN
    or an infinity (also in ``prev_row``, row 0 of a history, when ``start``), else
    ABOVE_BOUND if the largest magnitude exceeds ``max_abs``, else EVENTS_OVERFLOW if a shard
    has more events than its buffer holds, else ACCEPTED."""
    top = 0.0
    overflow = False
    for k in range(nev.size):
        if nev[k] < 0:
            return NOT_FINITE
        top = max(top, peak[k])
        overflow |= nev[k] > ev_capacity
    if start:
        for x in prev_row:
            if x - x != 0.0:
                return NOT_FINITE
            top = max(top, abs(float(x)))
    if not top <= max_abs:
        return ABOVE_BOUND
    return EVENTS_OVERFLOW if overflow else ACCEPTED


@njit(cache=True, nogil=True, error_model="numpy")
def count_block(phases, slot, board, generation, shared, block, prev_row, start, n_rows, last_row, first_index,
                max_abs,
                bounds, ev_at, ev_val, nev, peak, q, clo_n,
                dscr, pool_v, pool_i, offset, cap, plen, top_v, top_i, dirn, v, Y, start_i,
                counted, maxrng, half_at_start,
                keep, record, clo_ch, clo_r, clo_m, clo_w, clo_s, clo_i, damage_here, m, dsum, dcomp):
    """One thread's part of counting a block over shards of channels (``bounds``: shard k is
    channels ``bounds[k]..bounds[k+1]-1``), the threads in one call each
    (``ChannelPool.run_shared``; ``slot`` 0 the calling thread, which publishes ``generation``
    on ``board`` as it starts), every item taken by whichever thread claims it first from
    ``shared`` (int64 counters, zeros at the start: see SCANS_CLAIMED...), so the result does
    not depend on which thread ran what.

    With ``phases & SCAN``: ``scan_reversals`` of every shard of ``block`` (``prev_row`` the row
    before it: ``nev[k]`` events in row k of ``ev_at``/``ev_val``, largest magnitude
    ``peak[k]``, ``q[k]`` = 0), then, once all are scanned, the ``block_verdict``, which the
    thread that finished the last scan publishes in ``shared`` (so that a worker that comes
    late, even after the call returned and the next one rewrote ``nev``/``peak``, reads this
    call's); anything but ACCEPTED returns it with nothing of the state changed. With ``phases & COUNT`` (after an
    accepted scan, or alone after the caller's checks): every shard's events from item
    ``q[k]`` by ``serve_events`` (``n_rows`` rows from global index ``first_index``, the last
    ``last_row``; ``q[k]``: where it stopped, ``clo_n[k]`` the closures it left in its row of
    the closure buffers), a first block (``start``) first setting each channel's state to its
    first sample ``prev_row``; the calling thread returns once every shard is done. Returns
    the scan's verdict if it refused the block, else (in slot 0) UNFINISHED if a shard stopped
    (``q[k]``: a channel's pool full, or its closures more than the buffer holds) or left
    closures to take (``clo_n[k]``), else ACCEPTED.
    """
    if slot == 0:
        _store_release(board, 0, generation)
    n_shards = bounds.size - 1
    if phases & SCAN:
        while True:
            k = claim(shared, SCANS_CLAIMED)
            if k >= n_shards:
                break
            nev[k] = scan_reversals(block, bounds[k], bounds[k + 1], prev_row, dirn, dscr, ev_at[k], ev_val[k],
                                    peak[k:k + 1])
            q[k] = 0
            if _fetch_add(shared, SCANS_DONE, 1) == n_shards - 1:     # the last scan: every shard's is done
                _store_release(shared, VERDICT, 1 + block_verdict(nev, peak, ev_at.shape[1], prev_row, start,
                                                                  max_abs))
        wait_for(shared, VERDICT, 1)
        verdict = _load_acquire(shared, VERDICT) - 1
        if verdict != ACCEPTED:
            return verdict
    if phases & COUNT:
        while True:
            k = claim(shared, COUNTS_CLAIMED)
            if k >= n_shards:
                break
            c0, c1 = bounds[k], bounds[k + 1]
            if start:      # every channel starts at its first sample (the starting point S)
                for c in range(c0, c1):
                    top_v[c] = prev_row[c]
                    top_i[c] = 0
                    dirn[c] = SINGLE
                    v[c] = prev_row[c]
                    Y[c] = -1.0
                    start_i[c] = 0
            if n_rows and q[k] < nev[k] + c1 - c0:
                q[k] = serve_events(last_row, n_rows - 1, first_index, c0, c1, q[k], nev[k], ev_at[k], ev_val[k],
                                    dscr, pool_v, pool_i, offset, cap, plen, top_v, top_i, dirn, v, Y, start_i,
                                    counted, maxrng, half_at_start, keep, record, clo_ch[k], clo_r[k], clo_m[k],
                                    clo_w[k], clo_s[k], clo_i[k], clo_n[k:k + 1], damage_here, m, dsum, dcomp)
            _fetch_add(shared, COUNTS_DONE, 1)
        if slot == 0:
            wait_for(shared, COUNTS_DONE, n_shards)
            for k in range(n_shards):
                if clo_n[k] or (n_rows and q[k] < nev[k] + bounds[k + 1] - bounds[k]):
                    return UNFINISHED
    return ACCEPTED


DAMAGE_CHUNK = 1024   # closed cycles per pass of add_damage (its scratch stays in L1)


@njit(cache=True, nogil=True, error_model="numpy")
def add_damage(clo_ch, clo_r, clo_m, clo_w, n, m, dsum, dcomp):
    """Add the Miner damage of the first ``n`` buffered closed cycles (channel, range, mean,
    count) to each channel's compensated sum, in buffer order.

    The same arithmetic as ``cycle_damage``, in passes over chunks: the S-N segment
    (branches: most cycles fall on one segment, so they are predicted well) per cycle; the
    mean-stress correction (when linear in the mean), the logarithms and the exponentials
    (``_exp_log.scaled_exp_vec``) in vectorised loops (each writing an array it does not read).

    Cycles of infinite life (amplitude 0, or below the last knot of a curve without a tail:
    the endurance limit, a cut-off) add exactly 0, which changes no bit of a compensated
    sum (never -0.0: its terms are >= 0); on such a curve they are left out of the passes
    (a stable, branch-free compaction first), so that a load mostly below the endurance
    limit costs little more than its counting.
    """
    sar = np.empty(DAMAGE_CHUNK)
    ls = np.empty(DAMAGE_CHUNK)
    arg = np.empty(DAMAGE_CHUNK)
    d = np.empty(DAMAGE_CHUNK)
    count = np.empty(DAMAGE_CHUNK)
    channel = np.empty(DAMAGE_CHUNK, dtype=np.int64)
    k_scratch = np.empty(DAMAGE_CHUNK, dtype=np.int64)
    s_knots, tail_infinite = m[4], m[9]
    endurance = s_knots[s_knots.size - 1]
    for k0 in range(0, n, DAMAGE_CHUNK):
        w = min(n, k0 + DAMAGE_CHUNK) - k0
        r = clo_r[k0:k0 + w]
        mean = clo_m[k0:k0 + w]
        if is_linear(m[0]):
            for k in range(w):
                sar[k] = linear_correction(0.5 * r[k], mean[k], m[1], m[3])
        else:
            for k in range(w):
                sar[k] = equivalent_amplitude(0.5 * r[k], mean[k], m[0], m[1], m[2], m[3])
        if tail_infinite:             # the cycles with a finite life, in order (k_scratch: their rows)
            kept = 0
            for k in range(w):
                k_scratch[_unsigned(kept)] = k
                kept += sar[k] >= endurance
            for j in range(kept):
                k = k_scratch[j]
                sar[j] = sar[_unsigned(k)]       # k >= j: read before written
                count[j] = clo_w[_unsigned(k0 + k)]
                channel[j] = clo_ch[_unsigned(k0 + k)]
        else:
            kept = w
            count[:w] = clo_w[k0:k0 + w]
            channel[:w] = clo_ch[k0:k0 + w]
        for k in range(kept):
            ls[k] = _exp_log.log(sar[k])
        for k in range(kept):
            arg[k] = -ln_cycles(sar[k], ls[k], m[4], m[5], m[6], m[7], m[8], m[9])
        _exp_log.scaled_exp_vec(arg, count, kept, d, k_scratch, sar, ls)   # (sar, ls: its scratch now)
        for k in range(kept):
            c = _unsigned(channel[k])
            dsum[c], dcomp[c] = _neumaier(dsum[c], dcomp[c], d[k])


@njit(cache=True, nogil=True, error_model="numpy")
def residue_max_range(pool_v, offset, plen, top_v, out):
    """Raise ``out[c]`` to the largest range between consecutive residue points of channel c."""
    for c in range(plen.size):
        L = plen[c]
        base = offset[c]
        for j in range(L):
            b = pool_v[base + j + 1] if j + 1 < L else top_v[c]
            r = abs(pool_v[base + j] - b)
            if r > out[c]:
                out[c] = r
