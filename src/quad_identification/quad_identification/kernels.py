"""
The identification's simulations: the project's plant kernel driven by recorded ESC commands.

Pure numba over batches (quad_plant_sim.model.plant_advance does the physics; nothing here
re-implements it). `rotor_pass` runs the motors through the whole recording (the rotor speeds
do not depend on the attitude in the model, Eqs. 4-6 and the DC motor), `simulate_windows`
flies many short windows at once, one row each: the rows of a Jacobian (one parameter set per
column) are one call.
"""
import numpy as np
from numba import njit

from quad_plant_sim import model as plant

OUT = 6      # per sample: roll, pitch, yaw [rad], p, q, r [rad/s]


@njit(cache=True)
def rotor_pass(Pp, esc, n_sub, h):
    """
    Return rotor speeds [S, K, 4] [rad/s] at every sample of esc [K, 4] for each Pp row [S].

    Starts at the steady speed of the first command (a recording may begin with the motors
    running); command k is held from sample k to k + 1 as the plant does. The attitude part of
    the state is kept at rest: it does not act on the motors.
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
                e[s, j] = esc[k, j]
            for j in range(6):
                X[s, j] = 0.0
        plant.plant_advance(Pp, X, e, d, n_sub, h)
    return out


@njit(cache=True)
def simulate_windows(Pp, X0, esc, n_sub, h):
    """
    Fly M windows of W samples; return the true state [M, W, OUT] at each sample time.

    Pp [M, NPP] and X0 [M, NX] per row (X0 = attitude, rates and rotor speeds at the window's
    first sample); esc [M, W, 4] the commands held after each sample. No disturbance torque.
    """
    M, W = esc.shape[0], esc.shape[1]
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
            for j in range(4):
                e[m, j] = esc[m, k, j]
        if k + 1 < W:
            plant.plant_advance(Pp, X, e, d, n_sub, h)
    return out
