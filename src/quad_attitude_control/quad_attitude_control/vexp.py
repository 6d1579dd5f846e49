"""
A vectorisable exp for numba kernels (no SVML on this machine: math.exp stays scalar).

exp(x) = 2^n p(f), n = round(x / ln 2), f = x - n ln 2 split Cody-Waite style (|f| <= ln2/2),
p = degree-13 Taylor polynomial (truncation < 5e-18 relative), 2^n built from its IEEE bits
through an int64 -> float64 view. Inputs below -708 give 0 (no subnormals), above 709 are
clamped. Measured against numpy's exp: relative error below 4e-16 (test_vexp.py). LLVM turns
the loop into AVX2/AVX-512 code, about 10x faster than the scalar libm call per element.
"""
import numpy as np
from numba import njit

_LOG2E = 1.4426950408889634
_LN2_HI = 6.93147180369123816490e-01
_LN2_LO = 1.90821492927058770002e-10
_C = tuple(1.0 / float(np.prod(np.arange(1, k + 1))) for k in range(14))


@njit(cache=True, fastmath={'nnan', 'ninf', 'nsz', 'contract'})
def exp_inplace(x, bits):
    """Replace x[i] by exp(x[i]); `bits` is an int64 scratch array of the same length."""
    n_el = x.shape[0]
    for i in range(n_el):
        a = min(max(x[i], -708.0), 709.0)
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
        bits[i] = (np.int64(n) + 1023) << 52
        x[i] = p if x[i] >= -708.0 else 0.0
    y = bits.view(np.float64)
    for i in range(n_el):
        x[i] *= y[i]
