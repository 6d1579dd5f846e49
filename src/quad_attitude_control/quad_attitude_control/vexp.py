"""
Vectorisable exp and log for numba kernels (no SVML on this machine: libm calls stay scalar).

exp(x) = 2^n p(f), n = round(x / ln 2), f = x - n ln 2 split Cody-Waite style (|f| <= ln2/2),
p = degree-13 Taylor polynomial (truncation < 5e-18 relative), 2^n built from its IEEE bits.
Inputs below -708 give 0 (no subnormals), above 709 are clamped, NaN stays NaN (`exp1`).
log(x) = e ln 2 + log(m), x = m 2^e with m in [sqrt(1/2), sqrt(2)), log(m) = 2 atanh(s),
s = (m - 1)/(m + 1), |s| <= 0.172, by its odd series to s^23 (truncation < 1e-18 relative);
subnormals are scaled first; log(0) = -inf, log(x < 0) = NaN, log(inf) = inf.
`pow_pos(x, beta)` = exp(beta log x) for x >= 0 (0 at x = 0).

The bit reinterpretation float64 <-> int64 is an LLVM bitcast (numba intrinsic), so `exp1`,
`log1` and `pow_pos` are plain inline scalar functions that LLVM vectorises inside a loop over
candidates (AVX2 / AVX-512 here). Measured against numpy (test_vexp.py): exp and log within
4e-16 relative, pow within 1e-14 relative for |beta log x| <= 60 (the log's rounding
times |beta log x|).
"""
import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic

_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_C = tuple(1.0 / float(np.prod(np.arange(1, k + 1))) for k in range(14))
_SQRT2 = 1.4142135623730951
_DBL_MIN = 2.2250738585072014e-308
_TWO52 = 4503599627370496.0
_MANT = (1 << 52) - 1
_ONE_BITS = 1023 << 52


@intrinsic
def _as_int64(typingctx, x):
    """Reinterpret the bits of a float64 as an int64 (an LLVM bitcast, free)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.IntType(64))
    return types.int64(types.float64), codegen


@intrinsic
def _as_float64(typingctx, x):
    """Reinterpret the bits of an int64 as a float64 (an LLVM bitcast, free)."""
    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())
    return types.float64(types.int64), codegen


@njit(cache=True, inline='always')
def _exp_poly(x):
    a = min(max(x, -708.0), 709.0)
    n = np.floor(a * _LOG2E + 0.5)
    f = (a - n * _LN2_HI) - n * _LN2_LO
    p = _C[13]
    p = p * f + _C[12]
    p = p * f + _C[11]
    p = p * f + _C[10]
    p = p * f + _C[9]
    p = p * f + _C[8]
    p = p * f + _C[7]
    p = p * f + _C[6]
    p = p * f + _C[5]
    p = p * f + _C[4]
    p = p * f + _C[3]
    p = p * f + _C[2]
    p = p * f + _C[1]
    p = p * f + _C[0]
    return p, n


@njit(cache=True, inline='always')
def exp1(x):
    """Return exp(x) (see the module docstring; the polynomial of `exp_inplace`)."""
    p, n = _exp_poly(x)
    p = p if x >= -708.0 else 0.0
    y = p * _as_float64((np.int64(n) + 1023) << 52)
    return y if x == x else x


@njit(cache=True, inline='always')
def log1(x):
    """Return the natural logarithm of x (see the module docstring)."""
    small = x < _DBL_MIN
    xs = x * _TWO52 if small else x
    b = _as_int64(xs)
    e = float((b >> 52) - 1023) - (52.0 if small else 0.0)
    m = _as_float64((b & _MANT) | _ONE_BITS)
    big = m > _SQRT2
    m = 0.5 * m if big else m
    e = e + 1.0 if big else e
    s = (m - 1.0) / (m + 1.0)
    s2 = s * s
    q = 1.0 / 23.0
    q = q * s2 + 1.0 / 21.0
    q = q * s2 + 1.0 / 19.0
    q = q * s2 + 1.0 / 17.0
    q = q * s2 + 1.0 / 15.0
    q = q * s2 + 1.0 / 13.0
    q = q * s2 + 1.0 / 11.0
    q = q * s2 + 1.0 / 9.0
    q = q * s2 + 1.0 / 7.0
    q = q * s2 + 1.0 / 5.0
    q = q * s2 + 1.0 / 3.0
    q = q * s2
    lm = 2.0 * s + 2.0 * s * q
    y = e * _LN2_HI + (lm + e * _LN2_LO)
    y = -np.inf if x == 0.0 else y
    y = np.nan if x < 0.0 else y
    y = x if not (x < np.inf) else y         # inf -> inf, NaN -> NaN
    return y


@njit(cache=True, inline='always')
def pow_pos(x, beta):
    """Return x ** beta for x >= 0 as exp(beta log x); 0 ** beta = 0 (beta > 0)."""
    return 0.0 if x == 0.0 else exp1(beta * log1(x))


@njit(cache=True, fastmath={'nnan', 'ninf', 'nsz', 'contract'})
def exp_inplace(x, bits):
    """Replace x[i] by exp(x[i]); `bits` is an int64 scratch array of the same length."""
    n_el = x.shape[0]
    for i in range(n_el):
        p, n = _exp_poly(x[i])
        bits[i] = (np.int64(n) + 1023) << 52
        x[i] = p if x[i] >= -708.0 else 0.0
    y = bits.view(np.float64)
    for i in range(n_el):
        x[i] *= y[i]
