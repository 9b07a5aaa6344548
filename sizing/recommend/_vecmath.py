"""Natural logarithm and exponential written for numba's loop vectoriser.

numba lowers ``math.log`` and ``math.exp`` to calls into the C library, one value at a
time (~4.5 ns each on the reference machine), and a loop that calls them cannot be
vectorised. These versions are branch-free arithmetic on the IEEE 754 bit pattern, so
LLVM turns a loop of them into SIMD code (~1.5-2 ns a value, AVX2/AVX-512), and they
inline into the kernels of :mod:`rotorbase.sizing.recommend.evaluate`.

Accuracy (tests/recommend/test_vecmath.py, against numpy over the whole double range):
``log`` within 5e-16 relative (2.3e-16 absolute near 1), ``exp`` within 3e-16
relative up to x = 709.4 (1e-13 in the last 0.35 below overflow); special values as
IEEE/numpy: log(0) = -inf, log(x < 0) = log(NaN) = NaN, log(inf) = inf, subnormal
arguments handled; exp(-inf) = 0, exp(inf) = inf, overflow to inf above 709.78. One
difference: exp flushes results below the smallest normal double (x < -708.4) to 0
where IEEE gives subnormal numbers (< 2.3e-308: irrelevant to the recommender).

Method (textbook, e.g. Muller, "Elementary Functions", 3rd ed., 2016, ch. 11):
- exp: x = k ln 2 + r with |r| <= ln 2 / 2 (Cody-Waite two-part ln 2), exp(r) by its
  Taylor series to r**13 (truncation < 4e-18), times 2**k built in the exponent bits;
- log: x = m 2**e with m in [sqrt(1/2), sqrt(2)), log m = 2 atanh(s), s = (m-1)/(m+1),
  |s| <= 0.172, by the odd series to s**21 (truncation < 1e-17).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic

LN2_HI = 6.93147180369123816490e-01  # ln 2 to 32 bits: k LN2_HI is exact for |k| < 2**20
LN2_LO = 1.90821492927058770002e-10  # ln 2 - LN2_HI
INV_LN2 = 1.4426950408889634
SQRT2 = 1.4142135623730951
TWO54 = 18014398509481984.0  # scales subnormals to normal numbers
MIN_NORMAL = 2.2250738585072014e-308
EXP_OVERFLOW = 709.782712893384  # ln(largest double)
EXP_UNDERFLOW = -708.3964185322641  # ln(smallest normal double): below it, 0 (subnormals flushed)
# Inlined where used; fused multiply-add allowed (the Horner steps become FMAs).
_JIT = dict(inline="always", error_model="numpy", cache=True, fastmath={"contract"})


def compiled(**options):
    """``numba.njit(**options)``, falling back to no on-disk cache where none is writable.

    numba caches next to the module or in the user's cache directory; when neither is
    writable (a read-only install, no home directory) ``cache=True`` would refuse the
    function at import. Then it is compiled in memory, on each run's first use.
    """
    def wrap(func):
        try:
            return numba.njit(**options)(func)
        except RuntimeError:  # "cannot cache function ...: no locator available"
            return numba.njit(**dict(options, cache=False))(func)
    return wrap


@intrinsic
def _bits(typingctx, x):
    """The IEEE 754 bit pattern of a float64, as int64 (an LLVM bitcast: no instruction)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return types.int64(types.float64), codegen


@intrinsic
def _float(typingctx, b):
    """The float64 whose bit pattern is the int64 ``b``."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return types.float64(types.int64), codegen


@compiled(**_JIT)
def exp(x):
    """e**x, vectorisable (see the module docstring for accuracy and special values)."""
    k = math.floor(x * INV_LN2 + 0.5)
    if k > 1023.0:
        k = 1023.0
    if k < -1022.0:
        k = -1022.0
    r = (x - k * LN2_HI) - k * LN2_LO
    p = 1.0 / 6227020800.0
    p = 1.0 / 479001600.0 + r * p
    p = 1.0 / 39916800.0 + r * p
    p = 1.0 / 3628800.0 + r * p
    p = 1.0 / 362880.0 + r * p
    p = 1.0 / 40320.0 + r * p
    p = 1.0 / 5040.0 + r * p
    p = 1.0 / 720.0 + r * p
    p = 1.0 / 120.0 + r * p
    p = 1.0 / 24.0 + r * p
    p = 1.0 / 6.0 + r * p
    p = 0.5 + r * p
    p = 1.0 + r * p
    p = 1.0 + r * p
    y = p * _float((np.int64(k) + 1023) << 52)
    if x > EXP_OVERFLOW:
        y = math.inf
    if x < EXP_UNDERFLOW:
        y = 0.0
    if x != x:
        y = x
    return y


@compiled(**_JIT)
def log(x):
    """Natural logarithm, vectorisable (see the module docstring)."""
    sub = x < MIN_NORMAL
    b = _bits(x * TWO54 if sub else x)
    e = (b >> 52) - (1023 + 54 if sub else 1023)
    m = _float((b & 0x000FFFFFFFFFFFFF) | 0x3FF0000000000000)  # mantissa in [1, 2)
    if m > SQRT2:
        m *= 0.5
        e += 1
    s = (m - 1.0) / (m + 1.0)
    s2 = s * s
    q = 1.0 / 21.0
    q = 1.0 / 19.0 + s2 * q
    q = 1.0 / 17.0 + s2 * q
    q = 1.0 / 15.0 + s2 * q
    q = 1.0 / 13.0 + s2 * q
    q = 1.0 / 11.0 + s2 * q
    q = 1.0 / 9.0 + s2 * q
    q = 1.0 / 7.0 + s2 * q
    q = 1.0 / 5.0 + s2 * q
    q = 1.0 / 3.0 + s2 * q
    q = 1.0 + s2 * q
    ef = np.float64(e)
    y = ef * LN2_HI + (2.0 * s * q + ef * LN2_LO)
    if x == math.inf:
        y = x
    if x == 0.0:
        y = -math.inf
    if not (x >= 0.0):  # negative or NaN
        y = math.nan
    return y


@compiled(error_model="numpy", cache=True)
def _log_array(x, out):
    for i in range(x.size):
        out[i] = log(x[i])


@compiled(error_model="numpy", cache=True)
def _exp_array(x, out):
    for i in range(x.size):
        out[i] = exp(x[i])


def _over(kernel, x) -> np.ndarray:
    x = np.ascontiguousarray(x, dtype=float).ravel()
    out = np.empty_like(x)
    kernel(x, out)
    return out


def log_array(x) -> np.ndarray:
    """:func:`log` over an array (for tests and benchmarks)."""
    return _over(_log_array, x)


def exp_array(x) -> np.ndarray:
    """:func:`exp` over an array (for tests and benchmarks)."""
    return _over(_exp_array, x)
