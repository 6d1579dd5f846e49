"""
The identification's simulations: the project's plant kernel driven by recorded ESC commands.

Pure numba over batches (quad_plant_sim.model.plant_advance does the physics; nothing here
re-implements it). `rotor_pass` runs the motors through the whole recording (the rotor speeds
do not depend on the attitude in the model, Eqs. 4-6 and the DC motor), `simulate_windows`
flies many short windows at once, one row each: the rows of a Jacobian (one parameter set per
column) are one call.

The command lag: on a stand flown in real time the command answering sample k reaches the
motors some sub-steps after that sample (the controller, the link, the board's read). `lags`
give, per sample, how many sub-steps of its period still run the previous command (0 <= lag <
n_sub; all 0 is the lockstep graph and the batch evaluator: a command holds from its sample).
"""
import numpy as np
from numba import njit

from quad_plant_sim import model as plant

OUT = 6      # per sample: roll, pitch, yaw [rad], p, q, r [rad/s]


@njit(cache=True)
def rotor_pass(Pp, esc, n_sub, h, lags):
    """
    Return rotor speeds [S, K, 4] [rad/s] at every sample of esc [K, 4] for each Pp row [S].

    Starts at the steady speed of the first command (a recording may begin with the motors
    running); command k holds from lags[k] sub-steps after sample k until lags[k + 1] after
    sample k + 1 (int64 [K], the module's docstring). The attitude part of the state is kept
    at rest: it does not act on the motors.
    """
    S, K = Pp.shape[0], esc.shape[0]
    out = np.empty((S, K, 4))
    X = np.zeros((S, plant.NX))
    e = np.empty((S, 4))
    for s in range(S):
        e[s] = esc[0]
    w0 = np.empty((S, 4))
    plant.motor_speed_steady(Pp, e, w0)
    X[:, plant.X_W1:plant.X_W1 + 4] = w0
    d = np.zeros((S, 3))
    for k in range(K):
        for s in range(S):
            for j in range(4):
                out[s, k, j] = X[s, plant.X_W1 + j]
            for j in range(6):
                X[s, j] = 0.0
        if lags[k] > 0:        # e still holds command k - 1
            plant.plant_advance(Pp, X, e, d, lags[k], h)
        for s in range(S):
            for j in range(4):
                e[s, j] = esc[k, j]
        plant.plant_advance(Pp, X, e, d, n_sub - lags[k], h)
    return out


@njit(cache=True)
def simulate_windows(Pp, X0, esc, n_sub, h, lags):
    """
    Fly M windows of W samples; return the true state [M, W, OUT] at each sample time.

    Pp [M, NPP] and X0 [M, NX] per row (X0 = attitude, rates and rotor speeds at the window's
    first sample); esc [M, W + 1, 4]: esc[m, 0] the command of the sample before the window,
    esc[m, k + 1] the command answering sample k, in force from lags[m, k] sub-steps after it
    (int64 [M, W], the module's docstring). No disturbance torque.
    """
    M, W = esc.shape[0], esc.shape[1] - 1
    X = X0.copy()
    out = np.empty((M, W, OUT))
    e = np.empty((M, 4))
    d = np.zeros((M, 3))
    for k in range(W):
        for m in range(M):
            out[m, k, 0] = X[m, plant.X_ROLL]
            out[m, k, 1] = X[m, plant.X_PITCH]
            out[m, k, 2] = X[m, plant.X_YAW]
            out[m, k, 3] = X[m, plant.X_ROLL_RATE]
            out[m, k, 4] = X[m, plant.X_PITCH_RATE]
            out[m, k, 5] = X[m, plant.X_YAW_RATE]
        if k + 1 == W:
            break
        # the period in pieces between the rows' distinct lags (one piece for all-zero lags):
        # in a piece a row runs the previous command until its own lag, then its new one
        cuts = np.unique(np.append(lags[:, k], n_sub))
        start = 0
        for c in cuts:
            if c <= start:
                continue
            for m in range(M):
                which = k if start < lags[m, k] else k + 1
                for j in range(4):
                    e[m, j] = esc[m, which, j]
            plant.plant_advance(Pp, X, e, d, c - start, h)
            start = c
    return out
