"""fpenv: subnormals flushed inside a kernel, the caller's floating-point mode restored."""
import numpy as np
from numba import njit
import pytest

from quad_attitude_control import fpenv, packing, variants


@njit
def _product_inside_and_after(x):
    old = fpenv.flush_subnormals()
    inside = x[0] * x[1]
    fpenv.restore(old)
    return inside, x[0] * x[1]


@pytest.mark.skipif(not fpenv.X86, reason='FTZ/DAZ are x86 MXCSR bits')
def test_flush_inside_restore_after():
    inside, after = _product_inside_and_after(np.array([1e-10, 1e-300]))
    assert inside == 0.0
    assert after == pytest.approx(1e-310)


def test_law_step_leaves_gradual_underflow_on():
    vid, P = packing.pack_params('adaptive_it2_nl_fopid', [{}])
    M = np.zeros((1, variants.NM))
    variants.reset_memory(P, M)
    esc = np.empty((1, 4))
    sig = np.empty((1, variants.NSIG))
    z = np.zeros((1, 3))
    variants.law_step(vid, P, M, z + 0.1, z, z, esc, sig)
    assert np.all(np.isfinite(esc))
    assert np.float64(1e-310) * np.float64(0.5) > 0.0
