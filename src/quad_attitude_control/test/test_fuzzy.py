"""IT2 fuzzy system: exact KM against the brute-force oracle, type-1 reduction, rule base."""
import numpy as np

from quad_attitude_control.fuzzy import (consequents, it2_eval, km_brute_force, km_exact,
                                         merged_firing, MF_SIZE, mf_exponents, pack_mfs,
                                         RULE_TABLE, rule_firing, W_FL, W_FU, W_SIZE)


def _random_mfs(rng):
    c1 = np.sort(rng.uniform(-1, 1, 7))
    c2 = np.sort(rng.uniform(-1, 1, 7))
    su1, su2 = rng.uniform(0.05, 0.4, 7), rng.uniform(0.05, 0.4, 7)
    sl1, sl2 = su1 * rng.uniform(0.1, 1.0, 7), su2 * rng.uniform(0.1, 1.0, 7)
    return c1, su1, sl1, c2, su2, sl2


def test_rule_base_is_the_clamped_diagonal():
    for i in range(7):
        for j in range(7):
            assert RULE_TABLE[i, j] == min(max(i + j - 3, 0), 6)


def test_km_equals_brute_force_over_all_switch_points():
    rng = np.random.default_rng(1)
    worst = 0.0
    for trial in range(3000):
        mfs = _random_mfs(rng)
        v1, v2 = rng.uniform(-1, 1, 2)
        hw = rng.uniform(0.0, 0.3)
        p = np.zeros(MF_SIZE)
        pack_mfs(p, *mfs)
        w, wl, wr = it2_eval(p, 0, v1, v2, hw)
        fu, fl = rule_firing(*mfs, v1, v2)
        ylo, yhi = consequents(hw)
        k = RULE_TABLE.ravel()
        bl, br = km_brute_force(fu, fl, ylo[k], yhi[k])
        worst = max(worst, abs(wl - bl), abs(wr - br))
        assert wl <= wr + 1e-15
        assert ylo[0] - 1e-12 <= wl and wr <= yhi[-1] + 1e-12
        assert abs(w - 0.5 * (bl + br)) < 1e-12
    assert worst < 1e-12


def test_km_random_firing_intervals_unmerged():
    """The running-sum KM on arbitrary sorted consequents equals the oracle."""
    rng = np.random.default_rng(2)
    for trial in range(3000):
        n = rng.integers(1, 8)
        fu = rng.uniform(0, 1, n) * (rng.uniform(size=n) > 0.2)
        fl = fu * rng.uniform(0, 1, n)
        y = np.sort(rng.uniform(-1, 1, n))
        hw = rng.uniform(0, 0.2, n)
        yl, yr = y - hw, y + hw
        order_l = np.argsort(yl)
        order_r = np.argsort(yr)
        wl, _ = km_exact(fu[order_l], fl[order_l], yl[order_l], yl[order_l])
        _, wr = km_exact(fu[order_r], fl[order_r], yr[order_r], yr[order_r])
        bl, br = km_brute_force(fu, fl, yl, yr)
        if fu.sum() == 0:
            assert (wl, wr) == (0.0, 0.0)
            continue
        assert abs(wl - bl) < 1e-12 and abs(wr - br) < 1e-12


def test_zero_fou_reduces_to_type1():
    rng = np.random.default_rng(3)
    for trial in range(500):
        c1, su1, _, c2, su2, _ = _random_mfs(rng)
        p = np.zeros(MF_SIZE)
        pack_mfs(p, c1, su1, su1, c2, su2, su2)
        v1, v2 = rng.uniform(-1, 1, 2)
        w, wl, wr = it2_eval(p, 0, v1, v2, 0.0)
        f, _ = rule_firing(c1, su1, su1, c2, su2, su2, v1, v2)
        y = -1.0 + RULE_TABLE.ravel() / 3.0
        t1 = np.dot(f, y) / f.sum()
        assert abs(w - t1) < 1e-12 and abs(wl - wr) < 1e-12


def test_zero_firing_is_guarded():
    p = np.zeros(MF_SIZE)
    pack_mfs(p, np.full(7, 50.0), np.full(7, 0.01), np.full(7, 0.005),
             np.full(7, 50.0), np.full(7, 0.01), np.full(7, 0.005))
    w, wl, wr = it2_eval(p, 0, 0.0, 0.0, 0.05)
    assert (w, wl, wr) == (0.0, 0.0, 0.0)


def test_merged_firing_sums_rules_sharing_a_consequent():
    rng = np.random.default_rng(4)
    mfs = _random_mfs(rng)
    p = np.zeros(MF_SIZE)
    pack_mfs(p, *mfs)
    mem, wk = np.zeros(28), np.zeros(W_SIZE)
    mf_exponents(p, 0, 0.3, -0.2, mem, 0)
    merged_firing(np.exp(mem), 0, wk)
    fu, fl = wk[W_FU:W_FU + 7], wk[W_FL:W_FL + 7]
    ru, rl = rule_firing(*mfs, 0.3, -0.2)
    k = RULE_TABLE.ravel()
    assert np.allclose(fu, np.bincount(k, ru, 7), rtol=1e-13)
    assert np.allclose(fl, np.bincount(k, rl, 7), rtol=1e-13)
