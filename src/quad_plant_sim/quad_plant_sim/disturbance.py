"""
Disturbance torques D_φ, D_θ, D_ψ of Eq. (15): a step and a 1−cos gust per candidate.

`Dp` float64[N, NDP] packs each candidate's schedule (columns D_*); `disturbance_at` evaluates
it at a time t [s] into float64[N, 3] [N m]; the plant holds that torque over a control step.
"""
import math

import numpy as np
from numba import njit

from .params import resolve

D_STEP_T, D_STEP_X, D_STEP_Y, D_STEP_Z = 0, 1, 2, 3
D_GUST_T, D_GUST_DUR, D_GUST_X, D_GUST_Y, D_GUST_Z = 4, 5, 6, 7, 8
NDP = 9

_KEYS = ('disturbance.step_time_s', 'disturbance.step_torque_roll',
         'disturbance.step_torque_pitch', 'disturbance.step_torque_yaw',
         'disturbance.gust_start_s', 'disturbance.gust_duration_s',
         'disturbance.gust_torque_roll', 'disturbance.gust_torque_pitch',
         'disturbance.gust_torque_yaw')


def pack_disturbance(params, n=None):
    """
    Return Dp float64[N, NDP] from one dict (repeated n times) or a list of N dicts.

    Keys as in config/plant_sim.yaml (`disturbance.*`); a time < 0 disables that disturbance.
    """
    rows = list(params) if isinstance(params, (list, tuple)) else [params] * (n or 1)
    Dp = np.empty((len(rows), NDP))
    for i, row in enumerate(rows):
        values = resolve(row)
        Dp[i] = [values[k] for k in _KEYS]
    return Dp


@njit(cache=True)
def disturbance_at(Dp, t, out):
    """
    Write the disturbance torques [N m] of every candidate at time t [s] into out[N, 3].

    Step: constant torque from step time on. Gust: T·(1 − cos(2π (t − t0)/dur))/2 during
    [t0, t0 + dur), peak T at mid-gust.
    """
    for i in range(Dp.shape[0]):
        step = 1.0 if (Dp[i, D_STEP_T] >= 0.0 and t >= Dp[i, D_STEP_T]) else 0.0
        tau = t - Dp[i, D_GUST_T]
        gust = 0.0
        if Dp[i, D_GUST_T] >= 0.0 and 0.0 <= tau < Dp[i, D_GUST_DUR]:
            gust = 0.5 * (1.0 - math.cos(2.0 * math.pi * tau / Dp[i, D_GUST_DUR]))
        for j in range(3):
            out[i, j] = step * Dp[i, D_STEP_X + j] + gust * Dp[i, D_GUST_X + j]
