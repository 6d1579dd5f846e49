"""
The five variants wired into one batch kernel, `law_step`, plus the packed layouts it reads.

Variant ids: 0 it2_fopid (DESIGN 4 steps 1-3), 1 it2_nl_fopid (1, 2, 4), 2 adaptive_it2_fopid
(5, 1-3), 3 adaptive_it2_nl_fopid (5, 1, 2, 4), 4 pid (6).

Kernel contract (all float64, C-contiguous, N candidates; built by packing.py):
    law_step(variant, P, M, r, y, ydot, esc_us, sig)
    variant int, P [N, NP] parameters, M [N, NM] memory (advanced in place), r/y/ydot [N, 3]
    setpoint / measured attitude [rad] / measured rates [rad/s] (roll, pitch, yaw),
    esc_us [N, 4] output pulse widths [us], sig [N, NSIG] output signals (SIGNAL_NAMES).
It is @njit, serial over candidates and callable from other @njit code (the tuner fuses it
with the plant); `law_step_parallel` runs it over blocks of candidates on all threads.

Signals. e = r - y (yaw wrapped to (-pi, pi]). edot = rdot - ydot with ydot the measured rate
and rdot the setpoint derivative: the backward difference (r_k - r_{k-1}) / Ts when its size is
at most setpoint_rate_max [rad/s], else 0. A ramp is therefore fed forward while a step of a
piecewise-constant setpoint counts as a jump with zero slope (no derivative kick); rdot = 0 on
the first step.

Bumpless variant switch: M[:, M_SWITCH] = 1 (set_variant does it) makes the next step restart
the new variant's dynamic memories from the current sample and add the offset
u_previous - u_new to each axis torque, decaying as exp(-t / bumpless_tau_s).
Non-finite input or output -> esc_stop_us on all four ESCs, signal `failsafe` = 1, memory kept.
"""
import math

import numpy as np
from numba import njit, prange

from .adaptive import adapt_gains
from .fopid import combine_linear
from .fractional import (J_EXP, K_EXACT, MS_INT1, MS_INT2, MS_PREV, MS_RING, MS_SIZE, MS_X0,
                         MS_Z, OP_B, OP_N, OP_R, OP_SCALE, OP_W)
from .fuzzy import km_block, merged_firing_block, W_BLOCK_SIZE, W_YL, W_YR
from .mixer import esc_pulse, rotor_speeds_sq
from .nonlinear import nonlinear_term
from .pid import pid_step
from .vexp import exp_inplace

VARIANT_IDS = {'it2_fopid': 0, 'it2_nl_fopid': 1, 'adaptive_it2_fopid': 2,
               'adaptive_it2_nl_fopid': 3, 'pid': 4}
V_PID = 4
BLOCK = 32

# Global columns of P: the raw global parameters in params.py order (variant excluded), then
# derived values. Literal here so the cached kernel can never see a stale layout.
G_RATE, G_U1, G_ARM, G_B, G_D, G_KTM, G_KEM, G_RM, G_VBAT = 0, 1, 2, 3, 4, 5, 6, 7, 8
G_US0, G_US1, G_USMIN, G_USMAX, G_USSTOP, G_TAU, G_ZONE, G_WATCHDOG = 9, 10, 11, 12, 13, 14, 15, 16
G_TS, G_BUMP, G_BUMPT = 17, 18, 19
NG = 20
# Per-axis columns (offset NG + axis * NA): raw fields in params.py order, then derived ones.
A_KP, A_KD, A_K1, A_K2, A_K3, A_MU, A_LAM, A_NL = 0, 1, 2, 3, 4, 5, 6, 7
A_GP, A_GD, A_LS, A_ASIGN, A_KPMIN, A_KPMAX, A_KDMIN, A_KDMAX = 19, 20, 21, 22, 23, 24, 25, 26
A_HW, A_TLIM, A_ILIM, A_DHZ, A_RDMAX = 27, 28, 29, 30, 31
A_PKP, A_PKI, A_PKD, A_PDHZ, A_PILIM = 32, 33, 34, 35, 36
A_MF_RAW = 37
A_MF = 79
A_DCOEF, A_PDCOEF = 121, 122
A_OPD, A_OPI = 123, 165
NA = 207
NP = NG + 3 * NA
# Memory columns: global flags, then per axis (offset MG + axis * MA).
M_FIRST, M_SWITCH = 0, 1
MG = 2
S_PREV_R, S_KP, S_KD, S_DLP, S_PINT, S_PDLP, S_UPREV, S_UOFF = 0, 1, 2, 3, 4, 5, 6, 7
S_UE, S_UT = 8, 9
S_OPD = 10
S_OPI = S_OPD + MS_SIZE
MA = S_OPI + MS_SIZE
NM = MG + 3 * MA
# Signals: per axis (offset axis * NSA), then failsafe.
SIGNAL_FIELDS = ('e', 'edot', 'v1', 'v2', 'w', 'w_lower', 'w_upper', 'kp', 'kd', 'u')
NSA = len(SIGNAL_FIELDS)
SIG_FAILSAFE = 3 * NSA
NSIG = SIG_FAILSAFE + 1
SIGNAL_NAMES = tuple(f'{a}.{f}' for a in ('roll', 'pitch', 'yaw') for f in SIGNAL_FIELDS) + (
    'failsafe',)


@njit(cache=True)
def _restart_axis(p, o, m, s):
    for k in range(S_DLP, MA):
        if k != S_UPREV and k != S_UOFF and k != S_UE and k != S_UT:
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
def _wrap(a):
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))


@njit(cache=True, nogil=True, error_model='numpy')
def law_step(variant, P, M, r, y, ydot, esc_us, sig):
    """
    Advance N candidates by one sample in place (see the module docstring for the arrays).

    Three passes over each block of BLOCK candidates (kept in cache). 1 (_pass_inputs, per
    candidate): errors, adaptive gains, fuzzy inputs and the 84 Gaussian exponents, written
    column-major (exponent rows x candidates). 2, candidates innermost (vectorised across the
    block): the exponentials, merged firing and exact KM of the three axes. 3 (_pass_outputs,
    per candidate): FOPID or PID, bumpless offset, mixer. Per candidate the operations and
    their order are those of the scalar functions (fuzzy.py, fractional.py, fopid.py, ...), so
    the result is bit-identical to them and independent of the blocking. P, M, esc_us and sig
    are read through flat views and no array is passed per candidate: each such pass cost two
    atomic reference-count updates, which were most of the step time before.
    """
    nc = P.shape[0]
    if nc == 0:
        return
    fuzzy = variant != V_PID
    b = min(BLOCK, nc)
    mem1 = np.zeros(84 * b)
    mem = mem1.reshape((84, b))
    bits = np.empty(84 * b, dtype=np.int64)
    hw = np.zeros((3, b))
    wk = np.zeros((W_BLOCK_SIZE, b))
    fz = np.zeros((9, b))
    ok = np.empty(b, dtype=np.bool_)
    # Flat views (the arrays are C-contiguous): per-candidate row views would cost two atomic
    # reference-count updates each, which dominated the step before.
    pf = P.reshape(P.size)
    mf = M.reshape(M.size)
    sf = sig.reshape(sig.size)
    ef = esc_us.reshape(esc_us.size)
    for a in range(0, nc, b):
        nb = min(b, nc - a)
        _pass_inputs(variant, pf, mf, r, y, ydot, sf, mem, hw, ok, a, nb)
        if fuzzy:
            exp_inplace(mem1, bits)
            for ax in range(3):
                _fuzzy_block(mem[ax * 28:ax * 28 + 28], hw[ax], wk, fz[3 * ax:3 * ax + 3], nb)
        _pass_outputs(variant, pf, mf, sf, ef, fz, ok, a, nb)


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
def _pass_inputs(variant, pf, mf, r, y, ydot, sf, mem, hw, ok, a, nb):
    """Pass 1 over candidates a .. a + nb - 1: errors, adaptive gains, fuzzy inputs, exponents."""
    for j in range(nb):
        n = a + j
        po = n * NP
        mo = n * NM
        gb = n * NSIG
        for i in range(NSIG):
            sf[gb + i] = 0.0
        good = True
        for ax in range(3):
            if not (math.isfinite(r[n, ax]) and math.isfinite(y[n, ax])
                    and math.isfinite(ydot[n, ax])):
                good = False
        ok[j] = good
        if not good:
            continue
        first = mf[mo + M_FIRST] > 0.5
        switch = mf[mo + M_SWITCH] > 0.5
        ts = pf[po + G_TS]
        for ax in range(3):
            o = po + NG + ax * NA
            s = mo + MG + ax * MA
            go = gb + ax * NSA
            if switch and not first:
                for k in range(S_DLP, MA):
                    if k != S_UPREV and k != S_UOFF and k != S_UE and k != S_UT:
                        mf[s + k] = 0.0
                mf[s + S_KP] = pf[o + A_KP]
                mf[s + S_KD] = pf[o + A_KD]
            e = r[n, ax] - y[n, ax]
            dr = r[n, ax] - mf[s + S_PREV_R]
            if ax == 2:
                e = _wrap(e)
                dr = _wrap(dr)
            rdot = dr / ts
            if first or abs(rdot) > pf[o + A_RDMAX]:
                rdot = 0.0
            mf[s + S_PREV_R] = r[n, ax]
            edot = rdot - ydot[n, ax]
            sf[go] = e
            sf[go + 1] = edot
            if variant == V_PID:
                continue
            # Steps 5 and 1 of DESIGN 4: adaptive gains (Eqs. 20-22), input scaling.
            kp = pf[o + A_KP]
            kd = pf[o + A_KD]
            if variant == 2 or variant == 3:
                kp, kd = adapt_gains(mf[s + S_KP], mf[s + S_KD], e, edot, ts, pf[o + A_GP],
                                     pf[o + A_GD], pf[o + A_LS], pf[o + A_ASIGN],
                                     pf[o + A_KPMIN], pf[o + A_KPMAX], pf[o + A_KDMIN],
                                     pf[o + A_KDMAX])
                mf[s + S_KP] = kp
                mf[s + S_KD] = kd
            v1 = min(max(kp * e, -1.0), 1.0)
            v2 = min(max(kd * edot, -1.0), 1.0)
            sf[go + 2] = v1
            sf[go + 3] = v2
            sf[go + 7] = kp
            sf[go + 8] = kd
            # The 28 Gaussian exponents of fuzzy.mf_exponents, one column per candidate.
            om = o + A_MF
            r0 = ax * 28
            for i in range(7):
                d = v1 - pf[om + i]
                d2 = d * d
                mem[r0 + i, j] = -pf[om + 7 + i] * d2
                mem[r0 + 7 + i, j] = -pf[om + 14 + i] * d2
                d = v2 - pf[om + 21 + i]
                d2 = d * d
                mem[r0 + 14 + i, j] = -pf[om + 28 + i] * d2
                mem[r0 + 21 + i, j] = -pf[om + 35 + i] * d2
            hw[ax, j] = pf[o + A_HW]


@njit(cache=True, nogil=True, error_model='numpy')
def _pass_outputs(variant, pf, mf, sf, ef, fz, ok, a, nb):
    """
    Pass 3 over candidates a .. a + nb - 1: FOPID (or PID), bumpless offset, mixer.

    The operations of fopid.fopid_terms / fractional.derivative_step, integral_step, gl_step,
    _offset and mixer.py written out on the flat arrays (same order, same results).
    """
    for j in range(nb):
        n = a + j
        po = n * NP
        mo = n * NM
        gb = n * NSIG
        eo = n * 4
        if not ok[j]:
            for i in range(4):
                ef[eo + i] = pf[po + G_USSTOP]
            sf[gb + SIG_FAILSAFE] = 1.0
            continue
        first = mf[mo + M_FIRST] > 0.5
        switch = mf[mo + M_SWITCH] > 0.5
        ts = pf[po + G_TS]
        tq0 = tq1 = tq2 = 0.0
        for ax in range(3):
            o = po + NG + ax * NA
            s = mo + MG + ax * MA
            go = gb + ax * NSA
            lim = pf[o + A_TLIM]
            if variant == V_PID:
                u, mf[s + S_PINT], mf[s + S_PDLP] = pid_step(
                    sf[go], sf[go + 1], mf[s + S_PINT], mf[s + S_PDLP], ts, pf[o + A_PKP],
                    pf[o + A_PKI], pf[o + A_PKD], pf[o + A_PDCOEF], pf[o + A_PILIM], lim)
                sf[go + 7] = pf[o + A_PKP]
                sf[go + 8] = pf[o + A_PKD]
            else:
                w = fz[3 * ax, j]
                uprev = mf[s + S_UPREV]
                hold = abs(uprev) >= lim and uprev * w > 0.0
                dw = 0.0
                iw = 0.0
                for op in range(2):
                    if op == 0:
                        # D^mu: Caputo (x(0) subtracted) or one difference first.
                        oo = o + A_OPD
                        ss = s + S_OPD
                        if first or switch:
                            mf[ss + MS_X0] = w
                            mf[ss + MS_PREV] = w
                        if pf[oo + OP_N] > 0.5:
                            x = (w - mf[ss + MS_PREV]) / ts
                        else:
                            x = w - mf[ss + MS_X0]
                        mf[ss + MS_PREV] = w
                    else:
                        # I^lambda: 1 or 2 clamped integrators, frozen while `hold`.
                        oo = o + A_OPI
                        ss = s + S_OPI
                        i1 = mf[ss + MS_INT1]
                        i2 = mf[ss + MS_INT2]
                        ilim = pf[o + A_ILIM]
                        if not hold:
                            i1 = min(max(i1 + ts * w, -ilim), ilim)
                            if pf[oo + OP_N] > 1.5:
                                i2 = min(max(i2 + ts * i1, -ilim), ilim)
                        mf[ss + MS_INT1] = i1
                        mf[ss + MS_INT2] = i2
                        x = i2 if pf[oo + OP_N] > 1.5 else i1
                    # Grunwald-Letnikov part (fractional.gl_step).
                    yv = pf[oo + OP_W] * x
                    for k in range(1, K_EXACT):
                        yv += pf[oo + OP_W + k] * mf[ss + MS_RING + k - 1]
                    xk = mf[ss + MS_RING + K_EXACT - 1]
                    for q in range(J_EXP):
                        z = pf[oo + OP_R + q] * mf[ss + MS_Z + q] + xk
                        mf[ss + MS_Z + q] = z
                        yv += pf[oo + OP_B + q] * z
                    for k in range(K_EXACT - 1, 0, -1):
                        mf[ss + MS_RING + k] = mf[ss + MS_RING + k - 1]
                    mf[ss + MS_RING] = x
                    yv = yv * pf[oo + OP_SCALE]
                    if op == 0:
                        dw = yv
                        d_coef = pf[o + A_DCOEF]
                        if d_coef > 0.0:
                            dw = mf[s + S_DLP] + d_coef * (dw - mf[s + S_DLP])
                            mf[s + S_DLP] = dw
                    else:
                        iw = yv
                if variant == 1 or variant == 3:
                    on = o + A_NL
                    zone = pf[po + G_ZONE]
                    u = (nonlinear_term(w, pf[on], pf[on + 1], pf[on + 2], pf[on + 3], zone)
                         + nonlinear_term(iw, pf[on + 4], pf[on + 5], pf[on + 6], pf[on + 7],
                                          zone)
                         + nonlinear_term(dw, pf[on + 8], pf[on + 9], pf[on + 10],
                                          pf[on + 11], zone))
                else:
                    u = combine_linear(w, iw, dw, pf[o + A_K1], pf[o + A_K2], pf[o + A_K3])
                sf[go + 4] = w
                sf[go + 5] = fz[3 * ax + 1, j]
                sf[go + 6] = fz[3 * ax + 2, j]
            u = min(max(u, -lim), lim)
            # Bumpless-transfer offset u0 (1 + t/tau) exp(-t/tau): zero slope at the switch.
            if first or pf[po + G_BUMPT] <= 0.0:
                mf[s + S_UOFF] = 0.0
                off = 0.0
            else:
                if switch:
                    mf[s + S_UOFF] = mf[s + S_UPREV] - u
                    mf[s + S_UE] = 1.0
                    mf[s + S_UT] = 0.0
                elif mf[s + S_UOFF] != 0.0:
                    mf[s + S_UE] *= pf[po + G_BUMP]
                    mf[s + S_UT] += pf[po + G_BUMPT]
                    if mf[s + S_UT] > 40.0:
                        mf[s + S_UOFF] = 0.0
                off = mf[s + S_UOFF] * (1.0 + mf[s + S_UT]) * mf[s + S_UE]
            u = min(max(u + off, -lim), lim)
            mf[s + S_UPREV] = u
            if ax == 0:
                tq0 = u
            elif ax == 1:
                tq1 = u
            else:
                tq2 = u
            sf[go + 9] = u
        mf[mo + M_FIRST] = 0.0
        mf[mo + M_SWITCH] = 0.0
        # Mixer (Eqs. 3-6) and the ESC map; non-finite -> the stop command.
        d = pf[po + G_D]
        s1, s2, s3, s4 = rotor_speeds_sq(pf[po + G_U1], tq0, tq1, tq2, pf[po + G_ARM],
                                         pf[po + G_B], d)
        good = True
        for i in range(4):
            w2 = s1 if i == 0 else (s2 if i == 1 else (s3 if i == 2 else s4))
            ef[eo + i] = esc_pulse(w2, d, pf[po + G_KTM], pf[po + G_KEM], pf[po + G_RM],
                                   pf[po + G_VBAT], pf[po + G_US0], pf[po + G_US1],
                                   pf[po + G_USMIN], pf[po + G_USMAX])
            if not math.isfinite(ef[eo + i]):
                good = False
        if not good:
            for i in range(4):
                ef[eo + i] = pf[po + G_USSTOP]
            sf[gb + SIG_FAILSAFE] = 1.0


@njit(cache=True, parallel=True)
def law_step_parallel(variant, P, M, r, y, ydot, esc_us, sig, block):
    """Run `law_step` over blocks of `block` candidates on all numba threads."""
    n = P.shape[0]
    nb = (n + block - 1) // block
    for b in prange(nb):
        a = b * block
        z = min(a + block, n)
        law_step(variant, P[a:z], M[a:z], r[a:z], y[a:z], ydot[a:z], esc_us[a:z], sig[a:z])
