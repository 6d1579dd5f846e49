"""
The 3-DoF stand: batch-first rotational dynamics and DC motors, integrated by fixed-step RK4.

Pure numpy + numba, no rclpy. Every kernel takes only numpy arrays and scalars, advances a whole
batch of stands in place and can be called from another @njit function (the tuner fuses
controller + plant into one compiled episode loop). Arrays have a leading candidate axis N.

Packed parameters `Pp` float64[N, NPP] (columns: quad_plant_sim.params.PLANT_PARAMS order, e.g.
`Pp[:, P['model.ixx']]`), state `X` float64[N, NX] with the columns X_* below.

Dynamics about the pivot (at the centre of gravity), Eq. (15) rows 2, 4, 6 with the gyroscopic
term of the rotor speed sum ω_r = −ω1 + ω2 − ω3 + ω4 (Eq. 16):

    Ix φ̈ = (Iy − Iz) θ̇ ψ̇ − J_r θ̇ ω_r + τ_φ − (K_rx + c_x) φ̇ − F_x(φ̇) + m g h sin φ + D_φ
    Iy θ̈ = (Iz − Ix) φ̇ ψ̇ + J_r φ̇ ω_r + τ_θ − (K_ry + c_y) θ̇ − F_y(θ̇) + m g h sin θ + D_θ
    Iz ψ̈ = (Ix − Iy) φ̇ θ̇         + τ_ψ − (K_rz + c_z) ψ̇ − F_z(ψ̇)                 + D_ψ

with K_r the aerodynamic drag torque (M_aero = K_r ω, Eq. 10), c the pivot's viscous friction,
F(v) = F_c sgn_s(v/v_s) a smooth Coulomb friction (`_coulomb`), h the CG height above the pivot
(0 by default: gravity exerts no torque) and D the disturbance torques. The Euler rates equal
the body rates (the small-angle form of Eq. 15 the paper uses).

Torques ('+' configuration, Eqs. 4-6): τ_φ = L b (ω4² − ω2²), τ_θ = L b (ω3² − ω1²),
τ_ψ = d (ω1² − ω2² + ω3² − ω4²). Eq. (15) multiplies U2, U3 by L once more although Eqs. (4), (5)
already contain L; we read that as a typo and apply L once (a torque in N m).

Motors (DC, Table 2): J_r ω̇ = K_tm i − d ω², i = (V − K_em ω)/R_m, V = duty · V_battery,
duty = (esc_us − esc_min)/(esc_max − esc_min) clipped to [0, 1]; thrust b ω². Linearised about
ω = 0 the time constant is J_r R_m/(K_tm K_em) = 5.6e-5·0.1/0.025² = 8.96 ms (8.4 ms at hover
where the drag adds 2 d ω). The hover command that gives m g total thrust is `hover_esc_us`.

Stand: roll and pitch stop inelastically at ±stop_angle (angle clamped, the rate into the stop
zeroed after every RK4 step; X_STOP_TIME accumulates the time spent on a stop); yaw is free and
wrapped to (−π, π]. RK4 with step h (1 ms), the ESC command and the disturbance torque held
over each call (one control step). Motor speeds are clamped at ≥ 0 (the ESCs do not reverse).
"""
import math

import numpy as np
from numba import njit, prange
from quad_attitude_control.fpenv import flush_subnormals, restore as restore_fpenv

from .params import PLANT_INDEX as P
from .params import NPP, UNCERTAIN, resolve

X_ROLL, X_ROLL_RATE, X_PITCH, X_PITCH_RATE, X_YAW, X_YAW_RATE = 0, 1, 2, 3, 4, 5
X_W1, X_W2, X_W3, X_W4 = 6, 7, 8, 9
X_STOP_TIME = 10     # [s] accumulated time on a roll or pitch stop
X_TIME = 11          # [s] simulated time
NX = 12

BLOCK = 64           # candidates integrated together (structure-of-arrays scratch fits L1)

# Column indices as plain ints so numba folds them.
_IXX, _IYY, _IZZ = P['model.ixx'], P['model.iyy'], P['model.izz']
_L, _M, _B, _D, _JR = (P['model.arm_length'], P['model.mass'], P['model.thrust_constant'],
                       P['model.drag_constant'], P['model.rotor_inertia'])
_KTM, _KEM, _RM = (P['model.motor_torque_constant'], P['model.motor_back_emf_constant'],
                   P['model.motor_resistance'])
_VBAT, _EMIN, _EMAX = P['battery.voltage'], P['esc.min_us'], P['esc.max_us']
_KRX, _KRY, _KRZ = P['model.aero_drag_roll'], P['model.aero_drag_pitch'], P['model.aero_drag_yaw']
_CVX, _CVY, _CVZ = (P['stand.viscous_friction_roll'], P['stand.viscous_friction_pitch'],
                    P['stand.viscous_friction_yaw'])
_CCX, _CCY, _CCZ = (P['stand.coulomb_friction_roll'], P['stand.coulomb_friction_pitch'],
                    P['stand.coulomb_friction_yaw'])
_VS, _STOP, _HCG, _G = (P['stand.coulomb_smoothing_rate'], P['stand.stop_angle'],
                        P['stand.cg_height'], P['model.gravity'])

# Per-candidate constants of the derivative, precomputed once per call (structure of arrays).
# _C_IX.. hold 1/I; _C_AX.. the Euler coupling coefficients (Iy − Iz), (Iz − Ix), (Ix − Iy).
(_C_IX, _C_IY, _C_IZ, _C_AX, _C_AY, _C_AZ, _C_LB, _C_D, _C_JR, _C_INVJR, _C_KM, _C_KEM,
 _C_DX, _C_DY, _C_DZ, _C_FX, _C_FY, _C_FZ, _C_IVS, _C_MGH, _C_TX, _C_TY, _C_TZ,
 _C_V1, _C_V2, _C_V3, _C_V4, _C_STOP) = range(28)
_NC = 28

# Offsets of the state rows in the flat block scratch (after the _NC constant rows).
(_R0, _R1, _R2, _R3, _R4, _R5, _R6, _R7, _R8, _R9, _R10, _R11) = [
    (_NC + j) * BLOCK for j in range(NX)]

_FASTMATH = {'contract', 'arcp', 'nsz', 'afn'}   # no nnan/ninf: divergence must stay visible


def pack_plant(params, n=None):
    """
    Return Pp float64[N, NPP] from one dict (repeated n times) or a list of N dicts.

    Dicts are keyed like config/plant_sim.yaml (flat 'model.ixx' or nested); missing keys take
    the defaults of quad_plant_sim.params; a bad name or value raises ValueError (one sentence).
    Keys that are not model constants (initial.*, disturbance.*, ...) are validated and ignored.
    """
    rows = list(params) if isinstance(params, (list, tuple)) else [params] * (n or 1)
    if n is not None and len(rows) != n:
        raise ValueError(f'pack_plant got {len(rows)} parameter dicts for n = {n}.')
    Pp = np.empty((len(rows), NPP))
    for i, row in enumerate(rows):
        values = resolve(row)
        for name, col in P.items():
            Pp[i, col] = values[name]
    return Pp


def perturb_plant(Pp, relative, seed):
    """
    Return a copy of Pp with mass, inertias and motor constants drawn within ±relative.

    Each candidate i draws its own uniform factors (1 + U(−relative, relative)) from
    numpy's generator seeded with (seed, i), so a candidate's draw does not depend on N.
    """
    out = np.array(Pp, dtype=np.float64, copy=True)
    cols = [P[name] for name in UNCERTAIN]
    for i in range(out.shape[0]):
        rng = np.random.default_rng([int(seed), i])
        out[i, cols] *= 1.0 + rng.uniform(-relative, relative, len(cols))
    return out


@njit(cache=True)
def initial_state(Pp, attitude0):
    """
    Return X float64[N, NX] at rest at attitude0 float64[N, 3] [rad] (roll, pitch, yaw).

    Roll and pitch are clipped to the stops; yaw is wrapped to (−π, π]; rotors stopped; t = 0.
    """
    n = Pp.shape[0]
    X = np.zeros((n, NX))
    for i in range(n):
        stop = Pp[i, _STOP]
        X[i, X_ROLL] = min(max(attitude0[i, 0], -stop), stop)
        X[i, X_PITCH] = min(max(attitude0[i, 1], -stop), stop)
        X[i, X_YAW] = wrap_angle(attitude0[i, 2])
    return X


@njit(cache=True, inline='always')
def wrap_angle(a):
    """Return angle a [rad] wrapped to (−π, π]."""
    return a - 2.0 * math.pi * math.ceil((a - math.pi) / (2.0 * math.pi))


@njit(cache=True)
def motor_speed_steady(Pp, esc_us, out):
    """
    Write the steady rotor speeds [rad/s] of esc_us float64[N, 4] into out float64[N, 4].

    Solves K_tm (V − K_em ω)/R_m = d ω² for ω ≥ 0 (the motor equation at ω̇ = 0).
    """
    for i in range(Pp.shape[0]):
        a = Pp[i, _D] * Pp[i, _RM] / Pp[i, _KTM]
        span = Pp[i, _EMAX] - Pp[i, _EMIN]
        for j in range(4):
            duty = min(max((esc_us[i, j] - Pp[i, _EMIN]) / span, 0.0), 1.0)
            v = duty * Pp[i, _VBAT]
            kem = Pp[i, _KEM]
            out[i, j] = 2.0 * v / (kem + math.sqrt(kem * kem + 4.0 * a * v))


def hover_esc_us(Pp):
    """Return float64[N]: the equal ESC pulse width [us] whose steady thrust 4 b ω² is m g."""
    Pp = np.atleast_2d(Pp)
    w = np.sqrt(Pp[:, _M] * Pp[:, _G] / (4.0 * Pp[:, _B]))
    v = Pp[:, _KEM] * w + Pp[:, _RM] * Pp[:, _D] * w * w / Pp[:, _KTM]
    duty = v / Pp[:, _VBAT]
    return Pp[:, _EMIN] + duty * (Pp[:, _EMAX] - Pp[:, _EMIN])


@njit(cache=True, inline='always')
def _sin_stand(a):
    # sin to 3e-8 for |a| <= 0.61 rad (the stand's range); a polynomial keeps the loop vectorised.
    a2 = a * a
    return a * (1.0 - a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0 * (1.0 - a2 / 72.0))))


@njit(cache=True, inline='always')
def _coulomb(v, inv_vs):
    # Smooth sign: u(15 − 10u² + 3u⁴)/8 on u = v/v_s clipped to ±1, C² at |u| = 1; branch-free
    # arithmetic (no sqrt, no tanh) so the candidate loop stays vectorisable.
    u = min(max(v * inv_vs, -1.0), 1.0)
    u2 = u * u
    return u * (15.0 - u2 * (10.0 - 3.0 * u2)) * 0.125


@njit(cache=True, inline='always', fastmath=_FASTMATH)
def _deriv(c, p, q, r, w1, w2, w3, w4, sp, sq):
    """Return (φ̈, θ̈, ψ̈, ω̇1..ω̇4); c = one candidate's constants (tuple: no refcounts)."""
    s1, s2, s3, s4 = w1 * w1, w2 * w2, w3 * w3, w4 * w4
    wr = -w1 + w2 - w3 + w4
    jr = c[_C_JR]
    ivs = c[_C_IVS]
    tx = c[_C_LB] * (s4 - s2) + c[_C_TX] + c[_C_MGH] * sp
    ty = c[_C_LB] * (s3 - s1) + c[_C_TY] + c[_C_MGH] * sq
    tz = c[_C_D] * (s1 - s2 + s3 - s4) + c[_C_TZ]
    pdd = (c[_C_AX] * q * r - jr * q * wr + tx - c[_C_DX] * p
           - c[_C_FX] * _coulomb(p, ivs)) * c[_C_IX]
    qdd = (c[_C_AY] * p * r + jr * p * wr + ty - c[_C_DY] * q
           - c[_C_FY] * _coulomb(q, ivs)) * c[_C_IY]
    rdd = (c[_C_AZ] * p * q + tz - c[_C_DZ] * r
           - c[_C_FZ] * _coulomb(r, ivs)) * c[_C_IZ]
    km, kem, d, inv = c[_C_KM], c[_C_KEM], c[_C_D], c[_C_INVJR]
    dw1 = (km * (c[_C_V1] - kem * w1) - d * s1) * inv
    dw2 = (km * (c[_C_V2] - kem * w2) - d * s2) * inv
    dw3 = (km * (c[_C_V3] - kem * w3) - d * s3) * inv
    dw4 = (km * (c[_C_V4] - kem * w4) - d * s4) * inv
    return pdd, qdd, rdd, dw1, dw2, dw3, dw4


@njit(cache=True)
def _load_block(Pp, X, esc_us, dist_torque, a, nb, w):
    # Row r of the flat scratch w holds constant/state r of the block's candidates: w[r*BLOCK+k].
    for k in range(nb):
        i = a + k
        ix, iy, iz = Pp[i, _IXX], Pp[i, _IYY], Pp[i, _IZZ]
        span = Pp[i, _EMAX] - Pp[i, _EMIN]
        duty = np.empty(4)
        for j in range(4):
            duty[j] = min(max((esc_us[i, j] - Pp[i, _EMIN]) / span, 0.0), 1.0)
            if duty[j] != duty[j]:          # NaN command: the ESC sees no valid pulse
                duty[j] = 0.0
        vb = Pp[i, _VBAT]
        row = (1.0 / ix, 1.0 / iy, 1.0 / iz, iy - iz, iz - ix, ix - iy,
               Pp[i, _L] * Pp[i, _B], Pp[i, _D], Pp[i, _JR], 1.0 / Pp[i, _JR],
               Pp[i, _KTM] / Pp[i, _RM], Pp[i, _KEM],
               Pp[i, _KRX] + Pp[i, _CVX], Pp[i, _KRY] + Pp[i, _CVY], Pp[i, _KRZ] + Pp[i, _CVZ],
               Pp[i, _CCX], Pp[i, _CCY], Pp[i, _CCZ], 1.0 / Pp[i, _VS],
               Pp[i, _M] * Pp[i, _G] * Pp[i, _HCG],
               dist_torque[i, 0], dist_torque[i, 1], dist_torque[i, 2],
               duty[0] * vb, duty[1] * vb, duty[2] * vb, duty[3] * vb, Pp[i, _STOP])
        for r in range(_NC):
            w[r * BLOCK + k] = row[r]
        for j in range(NX):
            w[(_NC + j) * BLOCK + k] = X[i, j]


@njit(cache=True, inline='always')
def _constants(w, k):
    return (w[0 * BLOCK + k], w[1 * BLOCK + k], w[2 * BLOCK + k], w[3 * BLOCK + k],
            w[4 * BLOCK + k], w[5 * BLOCK + k], w[6 * BLOCK + k], w[7 * BLOCK + k],
            w[8 * BLOCK + k], w[9 * BLOCK + k], w[10 * BLOCK + k], w[11 * BLOCK + k],
            w[12 * BLOCK + k], w[13 * BLOCK + k], w[14 * BLOCK + k], w[15 * BLOCK + k],
            w[16 * BLOCK + k], w[17 * BLOCK + k], w[18 * BLOCK + k], w[19 * BLOCK + k],
            w[20 * BLOCK + k], w[21 * BLOCK + k], w[22 * BLOCK + k], w[23 * BLOCK + k],
            w[24 * BLOCK + k], w[25 * BLOCK + k], w[26 * BLOCK + k], w[27 * BLOCK + k])


@njit(cache=True, fastmath=_FASTMATH)
def _rk4_block(w, nb, n_substeps, h):
    # Step-major: the candidate loop is innermost and branch-free so LLVM vectorises it. One flat
    # buffer with compile-time row offsets (rows of BLOCK) lets LLVM prove the rows do not alias;
    # with separate arrays it gives up ("too many memory checks").
    h2, h6 = 0.5 * h, h / 6.0
    for _ in range(n_substeps):
        for k in range(nb):
            ck = _constants(w, k)
            f, fd = w[_R0 + k], w[_R1 + k]
            t, td = w[_R2 + k], w[_R3 + k]
            s, sd = w[_R4 + k], w[_R5 + k]
            w1, w2, w3, w4 = w[_R6 + k], w[_R7 + k], w[_R8 + k], w[_R9 + k]
            a1 = _deriv(ck, fd, td, sd, w1, w2, w3, w4, _sin_stand(f), _sin_stand(t))
            f2, t2 = f + h2 * fd, t + h2 * td
            p2, q2, r2 = fd + h2 * a1[0], td + h2 * a1[1], sd + h2 * a1[2]
            a2 = _deriv(ck, p2, q2, r2, w1 + h2 * a1[3], w2 + h2 * a1[4], w3 + h2 * a1[5],
                        w4 + h2 * a1[6], _sin_stand(f2), _sin_stand(t2))
            f3, t3 = f + h2 * p2, t + h2 * q2
            p3, q3, r3 = fd + h2 * a2[0], td + h2 * a2[1], sd + h2 * a2[2]
            a3 = _deriv(ck, p3, q3, r3, w1 + h2 * a2[3], w2 + h2 * a2[4], w3 + h2 * a2[5],
                        w4 + h2 * a2[6], _sin_stand(f3), _sin_stand(t3))
            f4, t4 = f + h * p3, t + h * q3
            p4, q4, r4 = fd + h * a3[0], td + h * a3[1], sd + h * a3[2]
            a4 = _deriv(ck, p4, q4, r4, w1 + h * a3[3], w2 + h * a3[4], w3 + h * a3[5],
                        w4 + h * a3[6], _sin_stand(f4), _sin_stand(t4))
            fn = f + h6 * (fd + 2.0 * p2 + 2.0 * p3 + p4)
            tn = t + h6 * (td + 2.0 * q2 + 2.0 * q3 + q4)
            sn = s + h6 * (sd + 2.0 * r2 + 2.0 * r3 + r4)
            fdn = fd + h6 * (a1[0] + 2.0 * a2[0] + 2.0 * a3[0] + a4[0])
            tdn = td + h6 * (a1[1] + 2.0 * a2[1] + 2.0 * a3[1] + a4[1])
            sdn = sd + h6 * (a1[2] + 2.0 * a2[2] + 2.0 * a3[2] + a4[2])
            stop = ck[_C_STOP]
            fc = min(max(fn, -stop), stop)
            tc = min(max(tn, -stop), stop)
            fdn = min(fdn, 0.0) if fc >= stop else fdn
            fdn = max(fdn, 0.0) if fc <= -stop else fdn
            tdn = min(tdn, 0.0) if tc >= stop else tdn
            tdn = max(tdn, 0.0) if tc <= -stop else tdn
            on_stop = max(abs(fc), abs(tc)) >= stop
            w[_R0 + k], w[_R1 + k], w[_R2 + k], w[_R3 + k] = fc, fdn, tc, tdn
            w[_R4 + k], w[_R5 + k] = sn, sdn
            w[_R6 + k] = max(w1 + h6 * (a1[3] + 2.0 * a2[3] + 2.0 * a3[3] + a4[3]), 0.0)
            w[_R7 + k] = max(w2 + h6 * (a1[4] + 2.0 * a2[4] + 2.0 * a3[4] + a4[4]), 0.0)
            w[_R8 + k] = max(w3 + h6 * (a1[5] + 2.0 * a2[5] + 2.0 * a3[5] + a4[5]), 0.0)
            w[_R9 + k] = max(w4 + h6 * (a1[6] + 2.0 * a2[6] + 2.0 * a3[6] + a4[6]), 0.0)
            w[_R10 + k] += h if on_stop else 0.0
            w[_R11 + k] += h


@njit(cache=True)
def _store_block(X, a, nb, w):
    for k in range(nb):
        i = a + k
        for j in range(NX):
            X[i, j] = w[(_NC + j) * BLOCK + k]
        X[i, X_YAW] = wrap_angle(w[(_NC + X_YAW) * BLOCK + k])


@njit(cache=True)
def plant_advance(Pp, X, esc_us, dist_torque, n_substeps, h):
    """
    Advance every stand in place by n_substeps RK4 steps of h [s] (Eqs. 4-6, 15, 16).

    Pp float64[N, NPP]; X float64[N, NX] (updated); esc_us float64[N, 4] pulse widths [us]
    held over the call; dist_torque float64[N, 3] disturbance torques D_φ, D_θ, D_ψ [N m]
    held over the call. Serial over N in blocks of BLOCK; call it on row slices from a prange
    (e.g. X[a:b]) to spread a batch over threads. Subnormal numbers are flushed to zero for the
    duration of the call (quad_attitude_control.fpenv: a rate decaying under pivot friction
    would otherwise make a step ~10x slower).
    """
    n = X.shape[0]
    w = np.empty((_NC + NX) * BLOCK)
    old = flush_subnormals()
    for a in range(0, n, BLOCK):
        nb = min(BLOCK, n - a)
        _load_block(Pp, X, esc_us, dist_torque, a, nb, w)
        _rk4_block(w, nb, n_substeps, h)
        _store_block(X, a, nb, w)
    restore_fpenv(old)


@njit(cache=True, parallel=True)
def plant_advance_parallel(Pp, X, esc_us, dist_torque, n_substeps, h, block):
    """Do `plant_advance` with the batch split into blocks of `block` rows over numba threads."""
    n = X.shape[0]
    nblocks = (n + block - 1) // block
    for b in prange(nblocks):
        a = b * block
        e = min(a + block, n)
        plant_advance(Pp[a:e], X[a:e], esc_us[a:e], dist_torque[a:e], n_substeps, h)


@njit(cache=True)
def total_thrust(Pp, X, out):
    """Write the total thrust b Σ ω_j² [N] (Eq. 3) of every stand into out float64[N]."""
    for i in range(X.shape[0]):
        s = 0.0
        for j in range(4):
            s += X[i, X_W1 + j] * X[i, X_W1 + j]
        out[i] = Pp[i, _B] * s
