"""The candidate-innermost (block) forms of the kernel against the scalar functions, bitwise."""
import numpy as np
import pytest
from quad_attitude_control import variants as v
from quad_attitude_control.fuzzy import (km_block, km_work, merged_firing, merged_firing_block,
                                         W_BLOCK_SIZE, W_SIZE, W_YL, W_YR)
from quad_attitude_control.packing import new_memory, new_outputs, pack_params
from quad_attitude_control.params import VARIANTS


def _memberships(rng, nb):
    mem = rng.random((28, nb)) ** 3
    mem[:, 0] = 0.0                       # zero firing: the guarded (0, 0) result
    mem[:7, 1] = 0.0                      # upper firing of v1 zero, lower not (inverted pair)
    mem[14:, 2] = mem[14:, 2] * 1e-300    # near-underflow products
    return mem


def test_block_firing_and_km_equal_the_scalar_path_bitwise():
    rng = np.random.default_rng(11)
    nb = 37
    mem = _memberships(rng, nb)
    hw = rng.uniform(0.0, 0.4, nb)
    wk = np.zeros((W_BLOCK_SIZE, nb))
    for k in range(7):
        wk[W_YL + k] = -1.0 + k / 3.0 - hw
        wk[W_YR + k] = -1.0 + k / 3.0 + hw
    blk = mem.copy()
    merged_firing_block(blk, wk, nb)
    wl = np.empty(nb)
    wr = np.empty(nb)
    km_block(wk, wl, wr, nb)
    for j in range(nb):
        col = np.ascontiguousarray(mem[:, j])
        w1 = np.zeros(W_SIZE)
        for k in range(7):
            w1[W_YL + k] = -1.0 + k / 3.0 - hw[j]
            w1[W_YR + k] = -1.0 + k / 3.0 + hw[j]
        merged_firing(col, 0, w1)
        assert np.array_equal(col, blk[:, j])
        assert km_work(w1, 7) == (wl[j], wr[j])
    assert wl[0] == wr[0] == 0.0


@pytest.mark.parametrize('variant', VARIANTS)
def test_kernel_result_does_not_depend_on_the_blocking(variant):
    """N = 2.5 blocks in one call equals one call per candidate, bit for bit, over 60 steps."""
    n = 5 * v.BLOCK // 2
    rng = np.random.default_rng(12)
    rows = []
    for _ in range(n):
        row = {}
        for axis in ('roll', 'pitch', 'yaw'):
            row[f'{axis}.mu'] = rng.uniform(0.1, 1.9)
            row[f'{axis}.lam'] = rng.uniform(0.1, 1.9)
            row[f'{axis}.consequent_halfwidth'] = rng.uniform(0.0, 0.3)
        rows.append(row)
    vid, P = pack_params(variant, rows)
    M = new_memory(P)
    M1 = M.copy()
    esc, sig = new_outputs(n)
    esc1, sig1 = new_outputs(n)
    stops = 0
    for k in range(60):
        r, y, yd = rng.normal(0, 0.3, (3, n, 3))
        if k == 30:
            y[::9, 1] = np.nan
        v.law_step(vid, P, M, r, y, yd, esc, sig)
        for i in range(n):
            s = slice(i, i + 1)
            v.law_step(vid, P[s], M1[s], r[s], y[s], yd[s], esc1[s], sig1[s])
        assert np.array_equal(esc, esc1) and np.array_equal(sig, sig1)
        assert np.array_equal(M, M1)
        stops += int(sig[:, v.SIG_FAILSAFE].sum())
    assert stops == len(range(0, n, 9))
