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
from .fopid import combine_linear, combine_nonlinear, fopid_terms
from .fractional import MS_SIZE
from .fuzzy import (km_block, merged_firing_block, mf_exponents_column, W_BLOCK_SIZE,
                    W_YL, W_YR)
from .mixer import esc_pulse, rotor_speeds_sq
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


@njit(cache=True, inline='always')
def _fuzzy_inputs(variant, p, o, m, s, e, edot, ts, g):
    """Run steps 5 and 1 of DESIGN 4 on one axis (adaptive gains, input scaling)."""
    kp = p[o + A_KP]
    kd = p[o + A_KD]
    if variant == 2 or variant == 3:
        kp, kd = adapt_gains(m[s + S_KP], m[s + S_KD], e, edot, ts, p[o + A_GP], p[o + A_GD],
                             p[o + A_LS], p[o + A_ASIGN], p[o + A_KPMIN], p[o + A_KPMAX],
                             p[o + A_KDMIN], p[o + A_KDMAX])
        m[s + S_KP] = kp
        m[s + S_KD] = kd
    g[2] = min(max(kp * e, -1.0), 1.0)
    g[3] = min(max(kd * edot, -1.0), 1.0)
    g[7] = kp
    g[8] = kd


@njit(cache=True, inline='always')
def _fuzzy_torque(variant, p, o, m, s, w, first, ts, zone):
    """Run step 3/4 of DESIGN 4 on one axis from the fuzzy output w; return the torque."""
    lim = p[o + A_TLIM]
    uprev = m[s + S_UPREV]
    hold = abs(uprev) >= lim and uprev * w > 0.0
    w, iw, dw = fopid_terms(p, o + A_OPD, o + A_OPI, m, s + S_OPD, s + S_OPI, w, first, ts,
                            p[o + A_ILIM], hold, p[o + A_DCOEF], s + S_DLP)
    if variant == 1 or variant == 3:
        return combine_nonlinear(w, iw, dw, p, o + A_NL, zone)
    return combine_linear(w, iw, dw, p[o + A_K1], p[o + A_K2], p[o + A_K3])


@njit(cache=True, inline='always')
def _offset(p, m, s, u, first, switch):
    """Return the bumpless-transfer offset u0 (1 + t/tau) exp(-t/tau): zero slope at the switch."""
    if first or p[G_BUMPT] <= 0.0:
        m[s + S_UOFF] = 0.0
        return 0.0
    if switch:
        m[s + S_UOFF] = m[s + S_UPREV] - u
        m[s + S_UE] = 1.0
        m[s + S_UT] = 0.0
    elif m[s + S_UOFF] != 0.0:
        m[s + S_UE] *= p[G_BUMP]
        m[s + S_UT] += p[G_BUMPT]
        if m[s + S_UT] > 40.0:
            m[s + S_UOFF] = 0.0
    return m[s + S_UOFF] * (1.0 + m[s + S_UT]) * m[s + S_UE]


@njit(cache=True, inline='always')
def _safe(p, esc, g):
    for i in range(4):
        esc[i] = p[G_USSTOP]
    g[SIG_FAILSAFE] = 1.0


@njit(cache=True, nogil=True, error_model='numpy')
def law_step(variant, P, M, r, y, ydot, esc_us, sig):
    """
    Advance N candidates by one sample in place (see the module docstring for the arrays).

    Three passes over each block of BLOCK candidates (kept in cache). 1, per candidate:
    errors, adaptive gains, fuzzy inputs and the 84 Gaussian exponents, written column-major
    (exponent rows x candidates). 2, candidates innermost (vectorised across the block): the
    exponentials, merged firing and exact KM of the three axes. 3, per candidate: FOPID (or
    PID), bumpless offset, mixer. Per candidate the operations and their order are those of
    the scalar functions (fuzzy.py, ...), so the result does not depend on the blocking.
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
    tq = np.empty(3)
    for a in range(0, nc, b):
        nb = min(b, nc - a)
        for j in range(nb):
            n = a + j
            ok[j] = _inputs(variant, P[n], M[n], r, y, ydot, n, sig[n], mem, j, hw)
        if fuzzy:
            exp_inplace(mem1, bits)
            for ax in range(3):
                _fuzzy_block(mem[ax * 28:ax * 28 + 28], hw[ax], wk, fz[3 * ax:3 * ax + 3], nb)
        for j in range(nb):
            n = a + j
            if ok[j]:
                _outputs(variant, P[n], M[n], sig[n], fz, j, tq, esc_us[n])
            else:
                _safe(P[n], esc_us[n], sig[n])


@njit(cache=True, inline='always')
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


@njit(cache=True, inline='always')
def _inputs(variant, p, m, r, y, ydot, n, g, mem, j, hw):
    """First pass on candidate n (column j): errors and fuzzy inputs; False on bad input."""
    g[:] = 0.0
    for ax in range(3):
        if not (math.isfinite(r[n, ax]) and math.isfinite(y[n, ax])
                and math.isfinite(ydot[n, ax])):
            return False
    first = m[M_FIRST] > 0.5
    switch = m[M_SWITCH] > 0.5
    ts = p[G_TS]
    for ax in range(3):
        o = NG + ax * NA
        s = MG + ax * MA
        go = ax * NSA
        if switch and not first:
            _restart_axis(p, o, m, s)
        e = r[n, ax] - y[n, ax]
        dr = r[n, ax] - m[s + S_PREV_R]
        if ax == 2:
            e = _wrap(e)
            dr = _wrap(dr)
        rdot = dr / ts
        if first or abs(rdot) > p[o + A_RDMAX]:
            rdot = 0.0
        m[s + S_PREV_R] = r[n, ax]
        edot = rdot - ydot[n, ax]
        g[go] = e
        g[go + 1] = edot
        if variant != V_PID:
            _fuzzy_inputs(variant, p, o, m, s, e, edot, ts, g[go:go + NSA])
            mf_exponents_column(p, o + A_MF, g[go + 2], g[go + 3], mem, ax * 28, j)
            hw[ax, j] = p[o + A_HW]
    return True


@njit(cache=True, inline='always')
def _outputs(variant, p, m, g, fz, j, tq, esc):
    """Last pass on candidate n (column j): FOPID (or PID), bumpless offset, mixer."""
    first = m[M_FIRST] > 0.5
    switch = m[M_SWITCH] > 0.5
    ts = p[G_TS]
    for ax in range(3):
        o = NG + ax * NA
        s = MG + ax * MA
        go = ax * NSA
        lim = p[o + A_TLIM]
        if variant == V_PID:
            u, m[s + S_PINT], m[s + S_PDLP] = pid_step(
                g[go], g[go + 1], m[s + S_PINT], m[s + S_PDLP], ts, p[o + A_PKP],
                p[o + A_PKI], p[o + A_PKD], p[o + A_PDCOEF], p[o + A_PILIM], lim)
            g[go + 7] = p[o + A_PKP]
            g[go + 8] = p[o + A_PKD]
        else:
            w = fz[3 * ax, j]
            u = _fuzzy_torque(variant, p, o, m, s, w, first or switch, ts, p[G_ZONE])
            g[go + 4] = w
            g[go + 5] = fz[3 * ax + 1, j]
            g[go + 6] = fz[3 * ax + 2, j]
        u = min(max(u, -lim), lim)
        u = min(max(u + _offset(p, m, s, u, first, switch), -lim), lim)
        m[s + S_UPREV] = u
        tq[ax] = u
        g[go + 9] = u
    m[M_FIRST] = 0.0
    m[M_SWITCH] = 0.0
    _mix(p, tq, esc, g)


@njit(cache=True, inline='always')
def _mix(p, tq, esc, g):
    s1, s2, s3, s4 = rotor_speeds_sq(p[G_U1], tq[0], tq[1], tq[2], p[G_ARM], p[G_B], p[G_D])
    ok = True
    for i, w2 in enumerate((s1, s2, s3, s4)):
        esc[i] = esc_pulse(w2, p[G_D], p[G_KTM], p[G_KEM], p[G_RM], p[G_VBAT], p[G_US0],
                           p[G_US1], p[G_USMIN], p[G_USMAX])
        if not math.isfinite(esc[i]):
            ok = False
    if not ok:
        _safe(p, esc, g)


@njit(cache=True, parallel=True)
def law_step_parallel(variant, P, M, r, y, ydot, esc_us, sig, block):
    """Run `law_step` over blocks of `block` candidates on all numba threads."""
    n = P.shape[0]
    nb = (n + block - 1) // block
    for b in prange(nb):
        a = b * block
        z = min(a + block, n)
        law_step(variant, P[a:z], M[a:z], r[a:z], y[a:z], ydot[a:z], esc_us[a:z], sig[a:z])
