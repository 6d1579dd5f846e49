"""
The five variants wired into one batch kernel, `law_step`, plus the packed layouts it reads.

Variant ids: 0 it2_fopid (DESIGN 4 steps 1-3), 1 it2_nl_fopid (1, 2, 4), 2 adaptive_it2_fopid
(5, 1-3), 3 adaptive_it2_nl_fopid (5, 1, 2, 4), 4 pid (6).

Kernel contract (all float64, C-contiguous, N candidates; built by packing.py):
    law_step(variant, P, M, r, y, ydot, esc_us, sig)
    variant int, P [N, NP] parameters, M [N, NM] memory (advanced in place), r/y/ydot [N, 3]
    setpoint / measured attitude [rad] / measured rates [rad/s] (roll, pitch, yaw),
    esc_us [N, 4] output pulse widths [us], sig [N, NSIG] output signals (SIGNAL_NAMES).
It is @njit, serial over candidates and callable from other @njit code; `law_step_parallel`
runs it over blocks of candidates on all threads. The work is done by `law_step_t`, the same
step on the transposed (candidate-innermost) arrays PT [NP, N], MT [NM, N], sigT [NSIG, N]:
law_step transposes in and out; the batch evaluator keeps the transposed arrays for a whole
episode and calls law_step_t directly (every loop then vectorises across candidates).

Signals. e = r - y (yaw wrapped to (-pi, pi]). edot = rdot - ydot with ydot the measured rate
and rdot the setpoint derivative: the backward difference (r_k - r_{k-1}) / Ts when its size is
at most setpoint_rate_max [rad/s], else 0. A ramp is therefore fed forward while a step of a
piecewise-constant setpoint counts as a jump with zero slope (no derivative kick); rdot = 0 on
the first step.

Bumpless variant switch: M[:, M_SWITCH] = 1 (set_variant does it) makes the next step restart
the new variant's dynamic memories from the current sample and add the offset
u_previous - u_new to each axis torque, decaying as exp(-t / bumpless_tau_s).
Non-finite input or output -> esc_stop_us on all four ESCs, signal `failsafe` = 1, memory kept.

Anti-windup (DESIGN 4 steps 3 and 6, §7), conditional integration against the actuator limits.
An axis saturates in direction S_SAT = sign(requested - applied torque) of the last step: the
law's output (bumpless offset included) cut by +-torque_limit, or, where that clamp did not
act, the torque the mixer could not allocate inside the ESC range (`mixer.mix_saturating`:
roll or pitch beyond what one rotor pair can make, yaw given up first). The integrators of
I^lambda, and the PID's integral, do not integrate an input of the sign of S_SAT (they may
unwind); the I^lambda integrators are never clamped (fractional.integral_step says why) and
stay frozen while the integral term has zero gain.
Integration band (conditional integration on a large error, issue 22): the I^lambda
integrators also stand still while the fuzzy stage's proportional input is outside
+-I_BAND of its range (|v1| = |Kp e| >= I_BAND). A stand pinned on its stop by a gust beyond
the actuators is not saturated in the actuators' sense (the torque stays inside the ESC range
while the error is 35 deg), and integrating there wound the suite-tuned sets (lambda ~1.1)
into a slam onto the opposite stop; inside the band a constant torque is still held.
The band holds for at most I_HOLD_MAX_S in a row (S_HOLD counts the time outside it): a gust
and a constant torque look alike until time tells them apart. Without the limit a constant
torque whose proportional-only error lies outside the band was never integrated out - the
stand sat tilted for good (committed sets of 0fbedbb, hold_torque with its roll torque raised:
it2_fopid 15.7 deg under 0.12 N m, PID 20.9 deg under 0.2 N m). A gust that pins the stand
longer than I_HOLD_MAX_S is integrated after it: the limit is the longest gust held.
"""
import math

import numpy as np
from numba import njit, prange

from .adaptive import adapt_gains, fuzzy_slope
from .fopid import combine_linear
from .fpenv import flush_subnormals, restore as restore_fpenv
from .fractional import (J_EXP, K_EXACT, MS_INT1, MS_INT2, MS_NBASE, MS_PREV, MS_RING,
                         MS_SIZE, MS_X0, MS_Z, OP_B, OP_N, OP_SCALE, OP_SIZE, OP_W, R_NODES)
from .fuzzy import km_block, merged_firing_block, W_BLOCK_SIZE, W_YL, W_YR
from .mixer import esc_pulse, mix_saturating
from .nonlinear import nonlinear_term
from .pid import I_BAND_RAD, pid_step
from .vexp import exp_inplace

VARIANT_IDS = {'it2_fopid': 0, 'it2_nl_fopid': 1, 'adaptive_it2_fopid': 2,
               'adaptive_it2_nl_fopid': 3, 'pid': 4}
V_PID = 4
BLOCK = 32
I_BAND = 0.5        # |v1| at and beyond which I^lambda does not integrate (module docstring)
I_HOLD_MAX_S = 8.0  # [s] the band holds at most this long in a row (module docstring)

# Global columns of P: the raw global parameters in params.py order (variant excluded), then
# derived values. Literal here so the cached kernel can never see a stale layout.
G_RATE, G_U1, G_ARM, G_B, G_D, G_KTM, G_KEM, G_RM, G_VBAT = 0, 1, 2, 3, 4, 5, 6, 7, 8
G_US0, G_US1, G_USMIN, G_USMAX, G_USSTOP, G_TAU, G_ZONE, G_WATCHDOG = 9, 10, 11, 12, 13, 14, 15, 16
G_TS, G_BUMP, G_BUMPT, G_LFUZZY, G_SMIN, G_SMAX = 17, 18, 19, 20, 21, 22
NG = 23
# Per-axis columns (offset NG + axis * NA): raw fields in params.py order, then derived ones.
A_KP, A_KD, A_K1, A_K2, A_K3, A_MU, A_LAM, A_NL = 0, 1, 2, 3, 4, 5, 6, 7
A_GP, A_GD, A_LS, A_ASIGN, A_KPMIN, A_KPMAX, A_KDMIN, A_KDMAX = 19, 20, 21, 22, 23, 24, 25, 26
A_HW, A_TLIM, A_DHZ, A_RDMAX = 27, 28, 29, 30
A_PKP, A_PKI, A_PKD, A_PDHZ, A_PILIM = 31, 32, 33, 34, 35
A_SIGP, A_SIGD, A_DZ, A_LSM, A_LMD, A_LLG, A_LTAU = 36, 37, 38, 39, 40, 41, 42
A_MF_RAW = 43
A_MF = 85
A_DCOEF, A_PDCOEF, A_LCOEF = 127, 128, 129
A_OPD = 130
assert J_EXP % 4 == 0, '_gl_cols steps the tail poles four at a time'
A_OPI = A_OPD + OP_SIZE
NA = A_OPI + OP_SIZE
NP = NG + 3 * NA
# Memory columns: global flags, then per axis (offset MG + axis * MA).
M_FIRST, M_SWITCH = 0, 1
MG = 2
S_PREV_R, S_KP, S_KD, S_DLP, S_PINT, S_PDLP, S_UPREV, S_UOFF = 0, 1, 2, 3, 4, 5, 6, 7
S_UE, S_UT, S_LAM, S_SAT, S_HOLD = 8, 9, 10, 11, 12
S_OPD = 13
S_OPI = S_OPD + MS_SIZE
MA = S_OPI + MS_SIZE
NM = MG + 3 * MA
# Signals: per axis (offset axis * NSA), then failsafe.
SIGNAL_FIELDS = ('e', 'edot', 'v1', 'v2', 'w', 'w_lower', 'w_upper', 'kp', 'kd', 'u', 'lam')
NSA = len(SIGNAL_FIELDS)
SIG_FAILSAFE = 3 * NSA
NSIG = SIG_FAILSAFE + 1
SIGNAL_NAMES = tuple(f'{a}.{f}' for a in ('roll', 'pitch', 'yaw') for f in SIGNAL_FIELDS) + (
    'failsafe',)


@njit(cache=True)
def _restart_axis(p, o, m, s):
    for k in range(S_DLP, MA):
        if k != S_UPREV and k != S_UOFF and k != S_UE and k != S_UT and k != S_SAT:
            m[s + k] = 0.0
    m[s + S_KP] = p[o + A_KP]
    m[s + S_KD] = p[o + A_KD]


@njit(cache=True)
def reset_memory(P, M):
    """Clear every memory in place (integrators, fractional histories, adaptive gains)."""
    for n in range(P.shape[0]):
        M[n, :] = 0.0
        M[n, M_FIRST] = 1.0
        for ax in range(3):
            _restart_axis(P[n], NG + ax * NA, M[n], MG + ax * MA)


@njit(cache=True, inline='always')
def _band_hold(MT, row, c, outside, ts):
    """Return whether the integration band holds this step; keep its time in MT[row, c]."""
    held = MT[row, c] + ts if outside else 0.0
    MT[row, c] = held
    return outside and held <= I_HOLD_MAX_S


@njit(cache=True, inline='always')
def _wrap(a):
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))


@njit(cache=True, nogil=True, error_model='numpy')
def law_step(variant, P, M, r, y, ydot, esc_us, sig):
    """
    Advance N candidates by one sample in place (see the module docstring for the arrays).

    Row-major entry point (the node, AttitudeLaw, tests): transposes P, M and sig into the
    candidate-innermost layout of `law_step_t`, steps, and copies M and sig back. Loops that
    step many samples (the batch evaluator) keep the transposed arrays and call `law_step_t`.
    """
    nc = P.shape[0]
    if nc == 0:
        return
    PT = np.ascontiguousarray(P.T)
    MT = np.ascontiguousarray(M.T)
    sigT = np.empty((NSIG, nc))
    law_step_t(variant, PT, MT, nc, r, y, ydot, esc_us, sigT, True)
    M[:, :] = MT.T
    sig[:, :] = sigT.T


@njit(cache=True)
def _fuzzy_block(mem, hw, wk, out, nb):
    """Step 2 of DESIGN 4 for one axis of a block: memberships -> rows w, w_l, w_r of out."""
    for k in range(7):
        for j in range(nb):
            wk[W_YL + k, j] = -1.0 + k / 3.0 - hw[j]
            wk[W_YR + k, j] = -1.0 + k / 3.0 + hw[j]
    merged_firing_block(mem, wk, nb)
    km_block(wk, out[1], out[2], nb)
    for j in range(nb):
        out[0, j] = 0.5 * (out[1, j] + out[2, j])


@njit(cache=True, nogil=True, error_model='numpy')
def _nl_cols(PT, on, w, iw, dw, out, a, nb):
    """F1(w) + F2(I w) + F3(D w) of Eq. (23) (fopid.combine_nonlinear) for columns a .. a+nb-1."""
    zone = PT[G_ZONE]
    for t in range(3):
        xs = w if t == 0 else (iw if t == 1 else dw)
        k1 = PT[on + 4 * t]         # one row view per parameter: the loop below vectorises
        k2 = PT[on + 4 * t + 1]
        alpha = PT[on + 4 * t + 2]
        beta = PT[on + 4 * t + 3]
        for j in range(nb):
            c = a + j
            f = nonlinear_term(xs[j], k1[c], k2[c], alpha[c], beta[c], zone[c])
            out[j] = f if t == 0 else out[j] + f


@njit(cache=True, nogil=True, error_model='numpy')
def _gl_cols(PT, oo, MT, ss, x, out, a, nb):
    """fractional.gl_step for columns a .. a + nb - 1: inputs x[:nb] -> out[:nb] (same order)."""
    # Per candidate the operations and their order are gl_step's; the tail runs four poles per
    # pass over the candidates so that out[j] and x_{n-K} are loaded once per four, not per pole.
    for j in range(nb):
        out[j] = PT[oo + OP_W, a + j] * x[j]
    for k in range(1, K_EXACT):
        for j in range(nb):
            out[j] += PT[oo + OP_W + k, a + j] * MT[ss + MS_RING + k - 1, a + j]
    for q in range(0, J_EXP, 4):
        r0 = R_NODES[q]
        r1 = R_NODES[q + 1]
        r2 = R_NODES[q + 2]
        r3 = R_NODES[q + 3]
        for j in range(nb):
            c = a + j
            xk = MT[ss + MS_RING + K_EXACT - 1, c]
            z0 = r0 * MT[ss + MS_Z + q, c] + xk
            z1 = r1 * MT[ss + MS_Z + q + 1, c] + xk
            z2 = r2 * MT[ss + MS_Z + q + 2, c] + xk
            z3 = r3 * MT[ss + MS_Z + q + 3, c] + xk
            MT[ss + MS_Z + q, c] = z0
            MT[ss + MS_Z + q + 1, c] = z1
            MT[ss + MS_Z + q + 2, c] = z2
            MT[ss + MS_Z + q + 3, c] = z3
            out[j] = (((out[j] + PT[oo + OP_B + q, c] * z0) + PT[oo + OP_B + q + 1, c] * z1)
                      + PT[oo + OP_B + q + 2, c] * z2) + PT[oo + OP_B + q + 3, c] * z3
    for k in range(K_EXACT - 1, 0, -1):
        for j in range(nb):
            MT[ss + MS_RING + k, a + j] = MT[ss + MS_RING + k - 1, a + j]
    for j in range(nb):
        MT[ss + MS_RING, a + j] = x[j]
        out[j] = out[j] * PT[oo + OP_SCALE, a + j]


@njit(cache=True, nogil=True, error_model='numpy')
def law_step_t(variant, PT, MT, nc, r, y, ydot, esc_us, sigT, signals):
    """
    Advance candidates 0 .. nc - 1 by one sample, candidate-innermost layout.

    PT [NP, N'] parameters and MT [NM, N'] memory (advanced in place) hold one candidate per
    column (N' >= nc; the transposes of law_step's P and M); r, y, ydot [>= nc, 3] and
    esc_us [>= nc, 4] are row-major as in law_step; sigT [NSIG, N'] receives the signals when
    `signals` is true (the tuner passes False and a [NSIG, 1] dummy). Every loop runs over the
    candidates of a block of BLOCK columns innermost, so LLVM vectorises the whole step (inputs
    and adaptive gains, the 84 Gaussian exponents, merged firing and exact KM, the six GL
    operators, the nonlinear terms, the bumpless offset and the mixer). Per candidate the
    operations and their order are those of the scalar functions (fuzzy.py, fractional.py,
    fopid.py, nonlinear.py, adaptive.py, pid.py, mixer.py), so a candidate's result does not
    depend on the blocking or on the other candidates. A candidate with a non-finite input
    keeps its memory (restored after the block), gets esc_stop_us on all four ESCs and
    signal `failsafe` = 1 (its other signals 0). Subnormal numbers are flushed to zero for
    the duration of the step (fpenv.py).
    """
    old = flush_subnormals()
    _law_step_t(variant, PT, MT, nc, r, y, ydot, esc_us, sigT, signals)
    restore_fpenv(old)


@njit(cache=True, nogil=True, error_model='numpy')
def _law_step_t(variant, PT, MT, nc, r, y, ydot, esc_us, sigT, signals):
    # The step of law_step_t (see there).
    if nc == 0:
        return
    fuzzy = variant != V_PID
    adaptive = variant == 2 or variant == 3
    nonlin = variant == 1 or variant == 3
    b = min(BLOCK, nc)
    # Scratch: three allocations carved into rows (a batch of one pays for every allocation).
    rows = np.zeros((84 + 3 + W_BLOCK_SIZE + 9 + 3 + 3 + 3 + 3 + 3, b))
    mem1 = rows[:84].reshape(84 * b)
    mem = rows[:84]
    hw = rows[84:87]
    wk = rows[87:87 + W_BLOCK_SIZE]
    o = 87 + W_BLOCK_SIZE
    fz = rows[o:o + 9]
    ev = rows[o + 9:o + 12]
    edv = rows[o + 12:o + 15]
    tq = rows[o + 15:o + 18]
    x = rows[o + 18]
    dwv = rows[o + 19]
    iwv = rows[o + 20]
    cut = rows[o + 21:o + 24]
    bits = np.empty(84 * b, dtype=np.int64)
    flags = np.empty((3, b), dtype=np.bool_)
    ok = flags[0]
    fi = flags[1]
    sw = flags[2]
    stash = np.empty((0, 0))
    for a in range(0, nc, b):
        nb = min(b, nc - a)
        # Non-finite inputs: keep that candidate's memory as it was (restored at the end).
        bad = 0
        for j in range(nb):
            good = True
            for ax in range(3):
                good = good and (math.isfinite(r[a + j, ax]) and math.isfinite(y[a + j, ax])
                                 and math.isfinite(ydot[a + j, ax]))
            ok[j] = good
            if not good:
                if bad == 0 and stash.shape[0] == 0:
                    stash = np.empty((NM, b))
                bad += 1
                for i in range(NM):
                    stash[i, j] = MT[i, a + j]
        for j in range(nb):
            fi[j] = MT[M_FIRST, a + j] > 0.5
            sw[j] = MT[M_SWITCH, a + j] > 0.5
        if signals:
            for i in range(NSIG):
                for j in range(nb):
                    sigT[i, a + j] = 0.0
        # Pass 1: errors, adaptive gains (step 5), fuzzy inputs and exponents (step 1).
        for ax in range(3):
            o = NG + ax * NA
            s = MG + ax * MA
            go = ax * NSA
            for j in range(nb):
                if sw[j] and not fi[j]:          # rare: column views are fine here
                    _restart_axis(PT[:, a + j], o, MT[:, a + j], s)
            for j in range(nb):
                c = a + j
                e = r[c, ax] - y[c, ax]
                dr = r[c, ax] - MT[s + S_PREV_R, c]
                if ax == 2:
                    e = _wrap(e)
                    dr = _wrap(dr)
                rdot = dr / PT[G_TS, c]
                rdot = 0.0 if (fi[j] or abs(rdot) > PT[o + A_RDMAX, c]) else rdot
                MT[s + S_PREV_R, c] = r[c, ax]
                ev[ax, j] = e
                edv[ax, j] = rdot - ydot[c, ax]
            if signals:
                for j in range(nb):
                    sigT[go, a + j] = ev[ax, j]
                    sigT[go + 1, a + j] = edv[ax, j]
            if not fuzzy:
                continue
            for j in range(nb):
                c = a + j
                e = ev[ax, j]
                edot = edv[ax, j]
                kp = PT[o + A_KP, c]
                kd = PT[o + A_KD, c]
                if adaptive:
                    # [I-8]: lambda(t) from |e|, low-passed, restarting at its raw value; fixed
                    # mode keeps lambda_s (computed either way and selected: no branch).
                    raw = fuzzy_slope(abs(e), PT[o + A_LSM, c], PT[o + A_LMD, c],
                                      PT[o + A_LLG, c])
                    lp = MT[s + S_LAM, c]
                    lp = raw if (fi[j] or sw[j]) else lp + PT[o + A_LCOEF, c] * (raw - lp)
                    MT[s + S_LAM, c] = lp
                    lam = lp if PT[G_LFUZZY, c] > 0.5 else PT[o + A_LS, c]
                    kp, kd = adapt_gains(MT[s + S_KP, c], MT[s + S_KD, c], e, edot, PT[G_TS, c],
                                         PT[o + A_GP, c], PT[o + A_GD, c], lam,
                                         PT[o + A_ASIGN, c], PT[o + A_KPMIN, c],
                                         PT[o + A_KPMAX, c], PT[o + A_KDMIN, c],
                                         PT[o + A_KDMAX, c], PT[o + A_SIGP, c],
                                         PT[o + A_SIGD, c], PT[o + A_DZ, c], PT[o + A_KP, c],
                                         PT[o + A_KD, c])
                    MT[s + S_KP, c] = kp
                    MT[s + S_KD, c] = kd
                    if signals:
                        sigT[go + 10, c] = lam
                v1 = min(max(kp * e, -1.0), 1.0)
                v2 = min(max(kd * edot, -1.0), 1.0)
                ev[ax, j] = v1          # e, edot are no longer needed by the fuzzy variants
                edv[ax, j] = v2
                hw[ax, j] = PT[o + A_HW, c]
                if signals:
                    sigT[go + 2, c] = v1
                    sigT[go + 3, c] = v2
                    sigT[go + 7, c] = kp
                    sigT[go + 8, c] = kd
            # The 28 Gaussian exponents of fuzzy.mf_exponents, one column per candidate.
            om = o + A_MF
            r0 = ax * 28
            for i in range(7):
                for j in range(nb):
                    d = ev[ax, j] - PT[om + i, a + j]
                    d2 = d * d
                    mem[r0 + i, j] = -PT[om + 7 + i, a + j] * d2
                    mem[r0 + 7 + i, j] = -PT[om + 14 + i, a + j] * d2
                    d = edv[ax, j] - PT[om + 21 + i, a + j]
                    d2 = d * d
                    mem[r0 + 14 + i, j] = -PT[om + 28 + i, a + j] * d2
                    mem[r0 + 21 + i, j] = -PT[om + 35 + i, a + j] * d2
        # Pass 2 (step 2): memberships, merged firing, exact KM of the three axes.
        if fuzzy:
            exp_inplace(mem1, bits)
            for ax in range(3):
                _fuzzy_block(mem[ax * 28:ax * 28 + 28], hw[ax], wk, fz[3 * ax:3 * ax + 3], nb)
        # Pass 3: FOPID (steps 3-4) or PID (step 6), bumpless offset.
        for ax in range(3):
            o = NG + ax * NA
            s = MG + ax * MA
            go = ax * NSA
            if not fuzzy:
                for j in range(nb):
                    c = a + j
                    band = _band_hold(MT, s + S_HOLD, c, abs(ev[ax, j]) >= I_BAND_RAD,
                                      PT[G_TS, c])
                    u, MT[s + S_PINT, c], MT[s + S_PDLP, c] = pid_step(
                        ev[ax, j], edv[ax, j], MT[s + S_PINT, c], MT[s + S_PDLP, c],
                        PT[G_TS, c], PT[o + A_PKP, c], PT[o + A_PKI, c], PT[o + A_PKD, c],
                        PT[o + A_PDCOEF, c], PT[o + A_PILIM, c], PT[o + A_TLIM, c],
                        MT[s + S_SAT, c], band)
                    tq[ax, j] = u
                if signals:
                    for j in range(nb):
                        sigT[go + 7, a + j] = PT[o + A_PKP, a + j]
                        sigT[go + 8, a + j] = PT[o + A_PKD, a + j]
            else:
                # D^mu, Caputo: x(0) or x'(0+) subtracted (derivative_step).
                oo = o + A_OPD
                ss = s + S_OPD
                for j in range(nb):
                    c = a + j
                    w = fz[3 * ax, j]
                    if fi[j] or sw[j]:
                        MT[ss + MS_PREV, c] = w
                        MT[ss + MS_NBASE, c] = 0.0
                    n_int = PT[oo + OP_N, c]
                    dv = (w - MT[ss + MS_PREV, c]) / PT[G_TS, c] if n_int > 0.5 else w
                    MT[ss + MS_PREV, c] = w
                    if MT[ss + MS_NBASE, c] <= n_int:
                        MT[ss + MS_X0, c] = dv
                        MT[ss + MS_NBASE, c] += 1.0
                    x[j] = dv - MT[ss + MS_X0, c]
                _gl_cols(PT, oo, MT, ss, x, dwv, a, nb)
                for j in range(nb):
                    c = a + j
                    d_coef = PT[o + A_DCOEF, c]
                    if d_coef > 0.0:
                        dwv[j] = MT[s + S_DLP, c] + d_coef * (dwv[j] - MT[s + S_DLP, c])
                        MT[s + S_DLP, c] = dwv[j]
                # I^lambda: 1 or 2 integrators (integral_step), frozen while the last step's
                # torque was cut in the direction of w (S_SAT, anti-windup), while the error is
                # outside the integration band (|v1| >= I_BAND; ev holds v1 here; at most
                # I_HOLD_MAX_S in a row) or while the integral term has no gain (nothing to
                # hold; no state to kick on a re-tune).
                oo = o + A_OPI
                ss = s + S_OPI
                gi = o + (A_NL + 4 if nonlin else A_K2)
                for j in range(nb):
                    c = a + j
                    w = fz[3 * ax, j]
                    gain = PT[gi, c] + PT[gi + 1, c] if nonlin else PT[gi, c]
                    band = _band_hold(MT, s + S_HOLD, c, abs(ev[ax, j]) >= I_BAND, PT[G_TS, c])
                    hold = MT[s + S_SAT, c] * w > 0.0 or gain == 0.0 or band
                    i1 = MT[ss + MS_INT1, c]
                    i2 = MT[ss + MS_INT2, c]
                    two = PT[oo + OP_N, c] > 1.5
                    if not hold:
                        i1 = i1 + PT[G_TS, c] * w
                        if two:
                            i2 = i2 + PT[G_TS, c] * i1
                    MT[ss + MS_INT1, c] = i1
                    MT[ss + MS_INT2, c] = i2
                    x[j] = i2 if two else i1
                _gl_cols(PT, oo, MT, ss, x, iwv, a, nb)
                if nonlin:
                    _nl_cols(PT, o + A_NL, fz[3 * ax], iwv, dwv, tq[ax], a, nb)
                else:
                    for j in range(nb):
                        c = a + j
                        tq[ax, j] = combine_linear(fz[3 * ax, j], iwv[j], dwv[j],
                                                   PT[o + A_K1, c], PT[o + A_K2, c],
                                                   PT[o + A_K3, c])
                if signals:
                    for j in range(nb):
                        sigT[go + 4, a + j] = fz[3 * ax, j]
                        sigT[go + 5, a + j] = fz[3 * ax + 1, j]
                        sigT[go + 6, a + j] = fz[3 * ax + 2, j]
            # Bumpless-transfer offset u0 (1 + t/tau) exp(-t/tau): zero slope at the switch.
            # cut = requested - applied torque (exactly 0 when neither clamp acts).
            for j in range(nb):
                c = a + j
                lim = PT[o + A_TLIM, c]
                u0 = tq[ax, j]
                u = min(max(u0, -lim), lim)
                if fi[j] or PT[G_BUMPT, c] <= 0.0:
                    MT[s + S_UOFF, c] = 0.0
                    off = 0.0
                else:
                    if sw[j]:
                        MT[s + S_UOFF, c] = MT[s + S_UPREV, c] - u
                        MT[s + S_UE, c] = 1.0
                        MT[s + S_UT, c] = 0.0
                    elif MT[s + S_UOFF, c] != 0.0:
                        MT[s + S_UE, c] *= PT[G_BUMP, c]
                        MT[s + S_UT, c] += PT[G_BUMPT, c]
                        if MT[s + S_UT, c] > 40.0:
                            MT[s + S_UOFF, c] = 0.0
                    off = MT[s + S_UOFF, c] * (1.0 + MT[s + S_UT, c]) * MT[s + S_UE, c]
                u = min(max(u + off, -lim), lim)
                MT[s + S_UPREV, c] = u
                tq[ax, j] = u
                cut[ax, j] = (u0 + off) - u
            if signals:
                for j in range(nb):
                    sigT[go + 9, a + j] = tq[ax, j]
        # Mixer (Eqs. 3-6) and the ESC map; non-finite -> the stop command. S_SAT of each
        # axis (the anti-windup's input for the next step) is the sign of the torque the law's
        # limit cut, else of what the mixer could not allocate inside the ESC range.
        for j in range(nb):
            c = a + j
            MT[M_FIRST, c] = 0.0
            MT[M_SWITCH, c] = 0.0
            d = PT[G_D, c]
            s1, s2, s3, s4, xr, xp, xy = mix_saturating(PT[G_U1, c], tq[0, j], tq[1, j],
                                                        tq[2, j], PT[G_ARM, c], PT[G_B, c], d,
                                                        PT[G_SMIN, c], PT[G_SMAX, c])
            for ax in range(3):
                x_ax = cut[ax, j]
                if x_ax == 0.0:
                    x_ax = xr if ax == 0 else (xp if ax == 1 else xy)
                MT[MG + ax * MA + S_SAT, c] = 1.0 if x_ax > 0.0 else (-1.0 if x_ax < 0.0 else 0.0)
            for i in range(4):
                w2 = s1 if i == 0 else (s2 if i == 1 else (s3 if i == 2 else s4))
                esc_us[c, i] = esc_pulse(w2, d, PT[G_KTM, c], PT[G_KEM, c], PT[G_RM, c],
                                         PT[G_VBAT, c], PT[G_US0, c], PT[G_US1, c],
                                         PT[G_USMIN, c], PT[G_USMAX, c])
        for j in range(nb):
            c = a + j
            good = ok[j]
            for i in range(4):
                good = good and math.isfinite(esc_us[c, i])
            if good:
                continue
            for i in range(4):
                esc_us[c, i] = PT[G_USSTOP, c]
            if not ok[j]:
                for i in range(NM):
                    MT[i, c] = stash[i, j]
            if signals:
                if not ok[j]:
                    for i in range(NSIG):
                        sigT[i, c] = 0.0
                sigT[SIG_FAILSAFE, c] = 1.0


@njit(cache=True, parallel=True)
def law_step_parallel(variant, P, M, r, y, ydot, esc_us, sig, block):
    """Run `law_step` over blocks of `block` candidates on all numba threads."""
    n = P.shape[0]
    nb = (n + block - 1) // block
    for b in prange(nb):
        a = b * block
        z = min(a + block, n)
        law_step(variant, P[a:z], M[a:z], r[a:z], y[a:z], ydot[a:z], esc_us[a:z], sig[a:z])
