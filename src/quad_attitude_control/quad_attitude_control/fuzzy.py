"""
Interval type-2 fuzzy system of Section 3.1: 2 inputs x 7 Gaussian IT2 sets, 49 rules.

- MFs (Eqs. 25-26, [I-3]): set i of input j has centre c_i, upper width sigma_upper_i and lower
  width sigma_lower_i <= sigma_upper_i, so the lower MF never exceeds the upper one.
- Rules ([I-1]): rule (i, j) fires output set k = clamp(i + j - 3, 0, 6), NL = 0 .. PL = 6.
- Firing (Eq. 27): product t-norm of the upper (lower) memberships.
- Consequents ([I-4]): set k is the interval [y_k - hw, y_k + hw], y_k = -1 + k/3.
- Type reduction (Eq. 29): centre of sets with the exact Karnik-Mendel switch points, output
  (w_l + w_r)/2 (Eq. 28). Exact without iteration: the consequents are sorted by construction,
  and the 49 rules share 7 consequents, so the firing intervals of rules with the same output
  set are added first (exact: an optimal switch point never separates equal consequents) and
  the minimum / maximum over all 8 switch points is taken from prefix and suffix sums.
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


# Work array layout of one evaluation (offsets into `wk`): firing, consequents, suffix sums.
W_FU, W_FL, W_YL, W_YR, W_SUF = 0, 7, 14, 21, 28
W_SIZE = W_SUF + 4 * (N_SETS + 1)
# Block work rows: W_SIZE plus four prefix sums (km_block).
W_PRE = W_SIZE
W_BLOCK_SIZE = W_PRE + 4


@njit(cache=True, inline='always')
def mf_exponents(p, o, v1, v2, arg, a0):
    """
    Write the 28 Gaussian exponents -(x - c)^2 / (2 sigma^2) of Eqs. (25)-(26) at arg[a0:].

    Order: v1 with sigma_upper, v1 with sigma_lower, v2 upper, v2 lower (7 sets each); the
    caller exponentiates them (vexp.exp_inplace, vectorised over a batch).
    """
    for i in range(N_SETS):
        d = v1 - p[o + i]
        d2 = d * d
        arg[a0 + i] = -p[o + N_SETS + i] * d2
        arg[a0 + N_SETS + i] = -p[o + 2 * N_SETS + i] * d2
        d = v2 - p[o + 3 * N_SETS + i]
        d2 = d * d
        arg[a0 + 2 * N_SETS + i] = -p[o + 4 * N_SETS + i] * d2
        arg[a0 + 3 * N_SETS + i] = -p[o + 5 * N_SETS + i] * d2


@njit(cache=True, inline='always')
def merged_firing(mem, a0, wk):
    """
    Fill wk[W_FU:], wk[W_FL:] with the upper/lower firing per output set (Eq. 27, merged).

    mem[a0:a0+28] are the memberships in mf_exponents order; rule (i, j) adds its product to
    output set clamp(i + j - 3, 0, 6) [I-1]. The upper of a pair is the larger value, so a
    lower width above the upper one cannot invert the interval (mem is sorted in place).
    """
    for i in range(2 * N_SETS):
        a = mem[a0 + i + (i // N_SETS) * N_SETS]
        b = mem[a0 + i + (i // N_SETS + 1) * N_SETS]
        mem[a0 + i + (i // N_SETS) * N_SETS] = max(a, b)
        mem[a0 + i + (i // N_SETS + 1) * N_SETS] = min(a, b)
    for k in range(N_SETS):
        wk[W_FU + k] = 0.0
        wk[W_FL + k] = 0.0
    for i in range(N_SETS):
        u1 = mem[a0 + i]
        l1 = mem[a0 + N_SETS + i]
        for j in range(N_SETS):
            k = min(max(i + j - 3, 0), 6)
            wk[W_FU + k] += u1 * mem[a0 + 2 * N_SETS + j]
            wk[W_FL + k] += l1 * mem[a0 + 3 * N_SETS + j]


@njit(cache=True, inline='always')
def km_work(wk, n):
    """
    Return (w_l, w_r) of Eq. (29) from wk (firing and sorted consequents, see W_*).

    Exact: the minimum (maximum) over all n + 1 switch points, each formed from a prefix sum
    and a suffix sum of direct terms (no running differences, which cancel when the upper
    firing dominates), so the result equals the brute-force oracle to rounding.
    Zero total firing gives (0, 0).
    """
    s_fly = W_SUF
    s_fl = W_SUF + n + 1
    s_fuy = W_SUF + 2 * (n + 1)
    s_fu = W_SUF + 3 * (n + 1)
    wk[s_fly + n] = 0.0
    wk[s_fl + n] = 0.0
    wk[s_fuy + n] = 0.0
    wk[s_fu + n] = 0.0
    for k in range(n - 1, -1, -1):
        wk[s_fly + k] = wk[s_fly + k + 1] + wk[W_FL + k] * wk[W_YL + k]
        wk[s_fl + k] = wk[s_fl + k + 1] + wk[W_FL + k]
        wk[s_fuy + k] = wk[s_fuy + k + 1] + wk[W_FU + k] * wk[W_YR + k]
        wk[s_fu + k] = wk[s_fu + k + 1] + wk[W_FU + k]
    wl = np.inf
    wr = -np.inf
    pl_num = 0.0
    pl_den = 0.0
    pr_num = 0.0
    pr_den = 0.0
    for cut in range(n + 1):
        den = pl_den + wk[s_fl + cut]
        if den > 0.0:
            wl = min(wl, (pl_num + wk[s_fly + cut]) / den)
        den = pr_den + wk[s_fu + cut]
        if den > 0.0:
            wr = max(wr, (pr_num + wk[s_fuy + cut]) / den)
        if cut < n:
            pl_num += wk[W_FU + cut] * wk[W_YL + cut]
            pl_den += wk[W_FU + cut]
            pr_num += wk[W_FL + cut] * wk[W_YR + cut]
            pr_den += wk[W_FL + cut]
    if not (wl <= wr):
        return 0.0, 0.0
    return wl, wr


@njit(cache=True)
def km_exact(fu, fl, yl, yr):
    """Return (w_l, w_r) of Eq. (29) for n <= 7 rules with sorted consequents yl, yr."""
    n = len(fu)
    wk = np.zeros(W_SIZE)
    for k in range(n):
        wk[W_FU + k] = fu[k]
        wk[W_FL + k] = fl[k]
        wk[W_YL + k] = yl[k]
        wk[W_YR + k] = yr[k]
    return km_work(wk, n)


@njit(cache=True)
def it2_eval(p, o, v1, v2, halfwidth):
    """Return (w, w_l, w_r) of the IT2 system for inputs v1, v2 in [-1, 1] (Eqs. 25-29)."""
    mem = np.empty(4 * N_SETS)
    wk = np.empty(W_SIZE)
    mf_exponents(p, o, v1, v2, mem, 0)
    for i in range(4 * N_SETS):
        mem[i] = np.exp(mem[i])
    for k in range(N_SETS):
        wk[W_YL + k] = -1.0 + k / 3.0 - halfwidth
        wk[W_YR + k] = -1.0 + k / 3.0 + halfwidth
    merged_firing(mem, 0, wk)
    wl, wr = km_work(wk, N_SETS)
    return 0.5 * (wl + wr), wl, wr


def km_brute_force(f_upper, f_lower, y_lower, y_upper):
    """
    Return (w_l, w_r): the oracle of Eq. (29), every one of the N+1 switch points tried.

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


# Block (structure-of-arrays) forms for the batch kernel: rows of [., B] arrays, candidates
# innermost, so LLVM vectorises across the candidates of a block (with error_model='numpy' in
# the caller, or the unguarded division of km_block raises); per candidate the same operations
# in the same order as the scalar functions above (bit-identical results).


@njit(cache=True)
def merged_firing_block(mem, wk, nb):
    """Block form of merged_firing: memberships mem[0:28, :] -> wk rows W_FU.., W_FL.."""
    for i in range(2 * N_SETS):
        ra = i + (i // N_SETS) * N_SETS
        rb = ra + N_SETS
        for j in range(nb):
            a = mem[ra, j]
            b = mem[rb, j]
            mem[ra, j] = max(a, b)
            mem[rb, j] = min(a, b)
    for k in range(N_SETS):
        for j in range(nb):
            wk[W_FU + k, j] = 0.0
            wk[W_FL + k, j] = 0.0
    for i in range(N_SETS):
        for q in range(N_SETS):
            k = min(max(i + q - 3, 0), 6)
            for j in range(nb):
                wk[W_FU + k, j] += mem[i, j] * mem[2 * N_SETS + q, j]
                wk[W_FL + k, j] += mem[N_SETS + i, j] * mem[3 * N_SETS + q, j]


@njit(cache=True, error_model='numpy')
def km_block(wk, wl, wr, nb):
    """Block form of km_work(wk, 7): rows of wk [W_BLOCK_SIZE, B] (see W_*) -> rows wl, wr."""
    n = N_SETS
    s_fly = W_SUF
    s_fl = W_SUF + n + 1
    s_fuy = W_SUF + 2 * (n + 1)
    s_fu = W_SUF + 3 * (n + 1)
    for j in range(nb):
        wk[s_fly + n, j] = 0.0
        wk[s_fl + n, j] = 0.0
        wk[s_fuy + n, j] = 0.0
        wk[s_fu + n, j] = 0.0
    for k in range(n - 1, -1, -1):
        for j in range(nb):
            wk[s_fly + k, j] = wk[s_fly + k + 1, j] + wk[W_FL + k, j] * wk[W_YL + k, j]
            wk[s_fl + k, j] = wk[s_fl + k + 1, j] + wk[W_FL + k, j]
            wk[s_fuy + k, j] = wk[s_fuy + k + 1, j] + wk[W_FU + k, j] * wk[W_YR + k, j]
            wk[s_fu + k, j] = wk[s_fu + k + 1, j] + wk[W_FU + k, j]
    for j in range(nb):
        wl[j] = np.inf
        wr[j] = -np.inf
        wk[W_PRE, j] = 0.0
        wk[W_PRE + 1, j] = 0.0
        wk[W_PRE + 2, j] = 0.0
        wk[W_PRE + 3, j] = 0.0
    for cut in range(n + 1):
        for j in range(nb):
            den = wk[W_PRE + 1, j] + wk[s_fl + cut, j]
            q = (wk[W_PRE, j] + wk[s_fly + cut, j]) / den
            wl[j] = min(wl[j], q) if den > 0.0 else wl[j]
            den = wk[W_PRE + 3, j] + wk[s_fu + cut, j]
            q = (wk[W_PRE + 2, j] + wk[s_fuy + cut, j]) / den
            wr[j] = max(wr[j], q) if den > 0.0 else wr[j]
        if cut < n:
            for j in range(nb):
                wk[W_PRE, j] += wk[W_FU + cut, j] * wk[W_YL + cut, j]
                wk[W_PRE + 1, j] += wk[W_FU + cut, j]
                wk[W_PRE + 2, j] += wk[W_FL + cut, j] * wk[W_YR + cut, j]
                wk[W_PRE + 3, j] += wk[W_FL + cut, j]
    for j in range(nb):
        if not (wl[j] <= wr[j]):
            wl[j] = 0.0
            wr[j] = 0.0
