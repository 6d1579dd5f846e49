"""Interval type-2 fuzzy system of Section 3.1: 2 inputs x 7 Gaussian IT2 sets, 49 rules.

- MFs (Eqs. 25-26, [I-3]): set i of input j has centre c_i, upper width sigma_upper_i and lower
  width sigma_lower_i <= sigma_upper_i, so the lower MF never exceeds the upper one.
- Rules ([I-1]): rule (i, j) fires output set k = clamp(i + j - 3, 0, 6), NL = 0 .. PL = 6.
- Firing (Eq. 27): product t-norm of the upper (lower) memberships.
- Consequents ([I-4]): set k is the interval [y_k - hw, y_k + hw], y_k = -1 + k/3.
- Type reduction (Eq. 29): centre of sets with the exact Karnik-Mendel switch points, output
  (w_l + w_r)/2 (Eq. 28). Exact without iteration: the consequents are sorted by construction,
  and the 49 rules share 7 consequents, so the firing intervals of rules with the same output
  set are added first (exact: an optimal switch point never separates equal consequents) and
  the minimum / maximum over all 8 switch points is taken directly.
Zero total firing (possible only far outside the sets) gives w_l = w_r = 0.
"""
import numpy as np
from numba import njit

N_SETS = 7
RULE_TABLE = np.clip(np.add.outer(np.arange(7), np.arange(7)) - 3, 0, 6)
# Packed MF layout: [c1(7), q1u(7), q1l(7), c2(7), q2u(7), q2l(7)], q = 1/(2 sigma^2).
MF_SIZE = 6 * N_SETS


def pack_mfs(out, c1, su1, sl1, c2, su2, sl2):
    """Write the MF parameters into out[:MF_SIZE], widths stored as q = 1/(2 sigma^2)."""
    for k, arr in enumerate((c1, su1, sl1, c2, su2, sl2)):
        arr = np.asarray(arr, dtype=float)
        out[k * N_SETS:(k + 1) * N_SETS] = arr if k % 3 == 0 else 0.5 / arr ** 2


def consequents(halfwidth):
    """Return (lower, upper) consequent endpoints of the 7 output sets [I-4]."""
    y = -1.0 + np.arange(N_SETS) / 3.0
    return y - halfwidth, y + halfwidth


@njit(cache=True, inline='always')
def _memberships(p, o, x, up, lo):
    for i in range(N_SETS):
        d = x - p[o + i]
        d2 = d * d
        a = np.exp(-p[o + N_SETS + i] * d2)
        b = np.exp(-p[o + 2 * N_SETS + i] * d2)
        up[i] = max(a, b)
        lo[i] = min(a, b)


@njit(cache=True, inline='always')
def merged_firing(p, o, v1, v2, fu, fl, scratch):
    """Fill fu, fl [7] with the upper/lower firing per output set (Eq. 27, rules merged)."""
    u1 = scratch[0:7]
    l1 = scratch[7:14]
    u2 = scratch[14:21]
    l2 = scratch[21:28]
    _memberships(p, o, v1, u1, l1)
    _memberships(p, o + 3 * N_SETS, v2, u2, l2)
    for k in range(N_SETS):
        fu[k] = 0.0
        fl[k] = 0.0
    for i in range(N_SETS):
        for j in range(N_SETS):
            k = min(max(i + j - 3, 0), 6)
            fu[k] += u1[i] * u2[j]
            fl[k] += l1[i] * l2[j]


@njit(cache=True, inline='always')
def km_exact(fu, fl, yl, yr):
    """Return (w_l, w_r) of Eq. (29) over sorted consequents yl, yr: min/max over switch points.

    Every switch point's sums are formed afresh (no running differences, which would cancel
    when the upper firing dominates), so the result matches the oracle to rounding.
    """
    n = len(fu)
    wl = np.inf
    wr = -np.inf
    for cut in range(n + 1):
        num_l = 0.0
        den_l = 0.0
        num_r = 0.0
        den_r = 0.0
        for k in range(n):
            if k < cut:
                a = fu[k]
                b = fl[k]
            else:
                a = fl[k]
                b = fu[k]
            num_l += a * yl[k]
            den_l += a
            num_r += b * yr[k]
            den_r += b
        if den_l > 0.0:
            wl = min(wl, num_l / den_l)
        if den_r > 0.0:
            wr = max(wr, num_r / den_r)
    if not (wl <= wr):
        return 0.0, 0.0
    return wl, wr


@njit(cache=True)
def it2_eval(p, o, v1, v2, halfwidth):
    """Return (w, w_l, w_r) of the IT2 system for inputs v1, v2 in [-1, 1] (Eqs. 25-29)."""
    scratch = np.empty(28)
    fu = np.empty(N_SETS)
    fl = np.empty(N_SETS)
    yl = np.empty(N_SETS)
    yr = np.empty(N_SETS)
    for k in range(N_SETS):
        yl[k] = -1.0 + k / 3.0 - halfwidth
        yr[k] = -1.0 + k / 3.0 + halfwidth
    merged_firing(p, o, v1, v2, fu, fl, scratch)
    wl, wr = km_exact(fu, fl, yl, yr)
    return 0.5 * (wl + wr), wl, wr


def km_brute_force(f_upper, f_lower, y_lower, y_upper):
    """Return (w_l, w_r): the oracle of Eq. (29), every one of the N+1 switch points tried.

    Works on any rule list (not merged): the rules are sorted by consequent endpoint, and for
    each switch point L the first L rules take the upper (for w_l) firing and the rest the lower.
    """
    f_upper, f_lower = np.asarray(f_upper, float), np.asarray(f_lower, float)
    out = []
    for y, first, rest in ((np.asarray(y_lower, float), f_upper, f_lower),
                           (np.asarray(y_upper, float), f_lower, f_upper)):
        order = np.argsort(y, kind='stable')
        ys, a, b = y[order], first[order], rest[order]
        vals = []
        for cut in range(len(ys) + 1):
            f = np.concatenate([a[:cut], b[cut:]])
            if f.sum() > 0:
                vals.append(np.dot(f, ys) / f.sum())
        out.append(vals)
    if not out[0] or not out[1]:
        return 0.0, 0.0
    return min(out[0]), max(out[1])


def rule_firing(c1, su1, sl1, c2, su2, sl2, v1, v2):
    """Return (upper, lower) firing of all 49 rules, row-major (i, j), by plain numpy (Eq. 27)."""
    def mf(c, s, x):
        return np.exp(-0.5 * ((x - np.asarray(c)) / np.asarray(s)) ** 2)
    u1, l1 = mf(c1, su1, v1), mf(c1, sl1, v1)
    u2, l2 = mf(c2, su2, v2), mf(c2, sl2, v2)
    return np.outer(u1, u2).ravel(), np.outer(l1, l2).ravel()
