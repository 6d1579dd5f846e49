"""
The seed study's episode loop: per-axis metrics on the measured signal and on the true attitude.

`episode_metrics` flies N episodes (one row per controller x noise seed) with the kernels of
the batch evaluator's `episode_costs`, in the same order per step: sensor sample (each row's
own noise stream) -> optional /attitude quaternion round trip -> `law_step_t` -> IAE and
envelope bookkeeping -> disturbance -> `plant_advance`. Its measured total J is the tuner's cost
bit for bit (test_episode_metrics.py); it also records, per axis,
IAE [deg s] (Eq. 41), MAE [deg] (Eq. 40) and RMSE [deg] (Eq. 42) of

- the measured error r_k - y_k (y: the published estimate, delayed and noisy, as the paper's
  HIL saw it), and
- the true error r_k - x_k (x: the stand's true attitude at the sample time; simulation only).

It is a separate function so that the tuner's hot path (episode_costs) does no extra work.
"""
import math

import numpy as np
from numba import njit, prange

from quad_attitude_control import variants as law
from quad_plant_sim import disturbance, sensor
from quad_plant_sim import model as plant
from quad_tuning import batch_eval as be

MEASURED, TRUE = 0, 1                 # score index of the metrics array
IAE, MAE, RMSE = 0, 1, 2              # metric index
SCORES = ('measured', 'true')
METRIC_NAMES = ('iae', 'mae', 'rmse')
RAD2DEG = be.RAD2DEG
BLOCK = 16                            # rows per parallel block (episodes, not candidates)


@njit(cache=True)
def _metrics_block(variant, P, Pp, Dp, X, S, rng, R, n_sub, h, ts, stop_rad, max_on_stop,
                   check_every, roundtrip, J, status, out):
    m = P.shape[0]
    K = R.shape[0]
    M = np.zeros((m, law.NM))
    law.reset_memory(P, M)
    PT = np.ascontiguousarray(P.T)
    MT = np.ascontiguousarray(M.T)
    no_signals = np.empty((law.NSIG, 1))
    r = np.empty((m, 3))
    y = np.empty((m, 3))
    ydot = np.empty((m, 3))
    esc = np.empty((m, 4))
    d = np.zeros((m, 3))
    acc = np.zeros((m, 2))              # as episode_costs: IAE so far [deg s], samples on a stop
    s_abs = np.zeros((m, 2, 3))         # sum |e| [rad] per score and axis
    s_sq = np.zeros((m, 2, 3))          # sum e^2 [rad^2]
    e_max = np.zeros((m, 2, 3))         # max |e| [rad]
    flown = np.zeros(m)                 # samples that count (until a row leaves the envelope)
    live = np.ones(m, dtype=np.bool_)
    xt = np.empty((m, 3))
    for k in range(K):
        # the true attitude at the sample time (the sensor publishes the previous one)
        for i in range(m):
            xt[i, 0] = X[i, plant.X_ROLL]
            xt[i, 1] = X[i, plant.X_PITCH]
            xt[i, 2] = X[i, plant.X_YAW]
        sensor.sensor_sample(Pp, X, S, rng, y, ydot)
        if roundtrip:
            be._message_roundtrip(y, m)
        for i in range(m):
            r[i, 0], r[i, 1], r[i, 2] = R[k, 0], R[k, 1], R[k, 2]
        law.law_step_t(variant, PT, MT, m, r, y, ydot, esc, no_signals, False)
        for i in range(m):
            if not live[i]:
                continue
            e0 = abs(r[i, 0] - y[i, 0])
            e1 = abs(r[i, 1] - y[i, 1])
            e2 = abs(be._wrap(r[i, 2] - y[i, 2]))
            acc[i, 0] += (e0 + e1 + e2) * ts * RAD2DEG
            if abs(y[i, 0]) >= stop_rad or abs(y[i, 1]) >= stop_rad:
                acc[i, 1] += 1.0
            flown[i] += 1.0
            for j in range(3):
                em = e0 if j == 0 else (e1 if j == 1 else e2)
                et = r[i, j] - xt[i, j]
                if j == 2:
                    et = be._wrap(et)
                et = abs(et)
                for sc in range(2):
                    e = em if sc == 0 else et
                    s_abs[i, sc, j] += e
                    s_sq[i, sc, j] += e * e
                    if e > e_max[i, sc, j]:
                        e_max[i, sc, j] = e
        disturbance.disturbance_at(Dp, X[0, plant.X_TIME], d)
        plant.plant_advance(Pp, X, esc, d, n_sub, h)
        final = k == K - 1
        if final or (k + 1) % check_every == 0:
            for i in range(m):
                if not live[i]:
                    continue
                st, cost = be._finish(i, acc, X, max_on_stop, math.inf, final)
                if st >= 0:
                    J[i] = cost
                    status[i] = st
                    live[i] = False
    for i in range(m):
        n = max(flown[i], 1.0)
        for sc in range(2):
            for j in range(3):
                out[i, sc, IAE, j] = s_abs[i, sc, j] * ts * RAD2DEG
                out[i, sc, MAE, j] = e_max[i, sc, j] * RAD2DEG
                out[i, sc, RMSE, j] = math.sqrt(s_sq[i, sc, j] * ts / (n * ts)) * RAD2DEG


@njit(cache=True, parallel=True)
def episode_metrics(variant, P, Pp, Dp, X0, S0, rng0, R, n_sub, h, ts, stop_rad, max_on_stop,
                    check_every, block, roundtrip, J, status, out):
    """
    Fly N episodes through setpoints R [K, 3] [rad]; write J [N], status [N], out [N, 2, 3, 3].

    Arguments as batch_eval.episode_costs without the bound (every row flies to the end) and
    without a shared noise table: each row draws from its own generator rng0[i] (a row per
    noise seed). J and status are episode_costs' (Eq. (38) [deg s], PENALTY when the row leaves
    the envelope). out[i, score, metric, axis]: score MEASURED / TRUE, metric IAE [deg s] /
    MAE [deg] / RMSE [deg], axis roll / pitch / yaw; a row that left the envelope keeps the
    metrics of the samples before it did.
    """
    n = P.shape[0]
    nb = (n + block - 1) // block
    for b in prange(nb):
        a = b * block
        z = min(a + block, n)
        _metrics_block(variant, P[a:z], Pp[a:z].copy(), Dp[a:z].copy(), X0[a:z].copy(),
                       S0[a:z].copy(), rng0[a:z].copy(), R, n_sub, h, ts, stop_rad,
                       max_on_stop, check_every, roundtrip, J[a:z], status[a:z], out[a:z])
