"""exp and log for the compiled kernel, written so that the compiler can vectorise them.

Calls to the C library's ``exp``/``log`` cannot be vectorised (numba has no vector math
library here), and a closed cycle's Miner damage needs one of each: that was half of the
counting time on rough signals.  These are the algorithms of fdlibm (Sun Microsystems,
1993; ``e_exp.c`` and ``e_log.c``, the basis of most C libraries' versions) with their
coefficients, written branch-free: argument reduction by ln 2 and a rational
approximation (exp), reduction of the mantissa to [sqrt(2)/2, sqrt(2)) and the
polynomial in s = f / (2 + f) (log).  Error below 1 ulp (fdlibm's bound; the tests
compare with the C library over the whole range, subnormals included).

Every damage value of the project (streaming, batch, residue, ``FatigueModel``) is
computed with these two functions, scalar or vectorised alike: the same operations in
the same order (no fused multiply-adds: numba does not contract without fastmath), so
the results are identical either way.  ``scaled_exp_vec`` is ``exp`` over an array split
into three loops (the same operations, so the same bits): one loop of the whole chain of
dependent operations is bound by its latency (each element waits for its predecessor
operation about 30 times; the core can overlap only as many elements as its scheduler
holds), three shorter chains let it overlap more of them (about 1.3x faster per element).
"""
import math

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic


@intrinsic
def _bits(typingctx, x):
    """The IEEE 754 bits of a float64 as an int64."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return types.int64(types.float64), codegen


@intrinsic
def _from_bits(typingctx, n):
    """The float64 with the IEEE 754 bits of an int64."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return types.float64(types.int64), codegen


LN2_HI = 6.93147180369123816490e-01     # ln 2 in two parts: LN2_HI has 32 trailing zero bits,
LN2_LO = 1.90821492927058770002e-10     # so k * LN2_HI is exact for |k| < 2^20
INV_LN2 = 1.44269504088896338700e+00
EXP_P1 = 1.66666666666666019037e-01
EXP_P2 = -2.77777777770155933842e-03
EXP_P3 = 6.61375632143793436117e-05
EXP_P4 = -1.65339022054652515390e-06
EXP_P5 = 4.13813679705723846039e-08

LOG_LG1 = 6.666666666666735130e-01
LOG_LG2 = 3.999999999940941908e-01
LOG_LG3 = 2.857142874366239149e-01
LOG_LG4 = 2.222219843214978396e-01
LOG_LG5 = 1.818357216161805012e-01
LOG_LG6 = 1.531383769920937332e-01
LOG_LG7 = 1.479819860511658591e-01
SQRT2 = 1.4142135623730951
SMALLEST_NORMAL = 2.2250738585072014e-308
TWO_54 = 18014398509481984.0
MANTISSA = 0x000fffffffffffff
EXPONENT_OF_ONE = 0x3ff0000000000000


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _exp_reduce(x):
    """exp's argument reduction: x (clamped to [-746, 710]) = k ln2 + hi - lo, as (k, hi, lo)."""
    xc = min(max(x, -746.0), 710.0)
    k = np.int64(math.floor(xc * INV_LN2 + 0.5))
    return k, xc - k * LN2_HI, k * LN2_LO


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _exp_reduced(hi, lo):
    """exp(hi - lo) for |hi - lo| <= ln2 / 2, from fdlibm's rational approximation."""
    r = hi - lo
    t = r * r
    c = r - t * (EXP_P1 + t * (EXP_P2 + t * (EXP_P3 + t * (EXP_P4 + t * EXP_P5))))
    return 1.0 - ((lo - (r * c) / (2.0 - c)) - hi)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _times_two_to(y, k):
    """y * 2**k as two powers of two (each a normal number)."""
    k1 = k >> 1
    return y * _from_bits((k1 + 1023) << 52) * _from_bits((k - k1 + 1023) << 52)


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def exp(x):
    """e**x (fdlibm e_exp.c): x = k ln2 + r, |r| <= ln2 / 2, exp(r) from a rational
    approximation, times 2**k as two powers of two (each a normal number, so the scaling
    is exact until the last product, which overflows to inf or rounds into the subnormal
    range as the true value does); x is first clamped to [-746, 710], outside which the
    result is 0 or inf anyway."""
    k, hi, lo = _exp_reduce(x)
    return _times_two_to(_exp_reduced(hi, lo), k)


@njit(cache=True, nogil=True, error_model="numpy")
def scaled_exp_vec(x, scale, n, out, k_scratch, hi_scratch, lo_scratch):
    """``out[i] = scale[i] * exp(x[i])`` for i < n, bit for bit, in three vectorised loops:
    the argument reduction, the rational approximation, the scaling by 2**k (see the module
    docstring); the scratch arrays (int64, float64, float64) hold at least n items."""
    for i in range(n):
        k_scratch[i], hi_scratch[i], lo_scratch[i] = _exp_reduce(x[i])
    for i in range(n):
        out[i] = _exp_reduced(hi_scratch[i], lo_scratch[i])
    for i in range(n):
        out[i] = scale[i] * _times_two_to(out[i], k_scratch[i])


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def log(x):
    """Natural logarithm (fdlibm e_log.c): x = 2**k (1 + f), 1 + f in [sqrt(2)/2, sqrt(2)),
    log(1 + f) = f - f**2/2 + s (f**2/2 + R(s**2)), s = f / (2 + f); log(0) = -inf,
    log(inf) = inf, NaN for x < 0."""
    subnormal = x < SMALLEST_NORMAL
    xs = x * TWO_54 if subnormal else x
    bits = _bits(xs)
    k = (bits >> 52) - 1023 - (54 if subnormal else 0)
    m = _from_bits((bits & MANTISSA) | EXPONENT_OF_ONE)
    high = m > SQRT2
    m = 0.5 * m if high else m
    k = k + 1 if high else k
    f = m - 1.0
    s = f / (2.0 + f)
    z = s * s
    w = z * z
    r = z * (LOG_LG1 + w * (LOG_LG3 + w * (LOG_LG5 + w * LOG_LG7))) + w * (LOG_LG2 + w * (LOG_LG4 + w * LOG_LG6))
    half_f2 = 0.5 * f * f
    dk = float(k)
    y = dk * LN2_HI - ((half_f2 - (s * (half_f2 + r) + dk * LN2_LO)) - f)
    y = math.inf if x == math.inf else y
    y = -math.inf if x == 0.0 else y
    return math.nan if x < 0.0 else y


@njit(cache=True, nogil=True, error_model="numpy")
def exp_vec(x, out):
    for i in range(x.size):
        out[i] = exp(x[i])


@njit(cache=True, nogil=True, error_model="numpy")
def log_vec(x, out):
    for i in range(x.size):
        out[i] = log(x[i])
