"""
The floor: the least cost an open-loop ESC sequence reaches on a scenario + stand (DESIGN §6).

No controller can do better than the best ESC sequence for the plant model, so that sequence's
cost is the floor against which each variant is shown as × floor. Rules, so the floor is fair:

- **No preview of setpoint changes.** The episode is cut at every setpoint change (and every
  disturbance onset). At each cut the optimiser plans the next `HORIZON_S` with the new setpoint
  held, as if it never changed again; that plan is flown until the next cut, then it plans anew
  from the state it reached. It never sees when or where the setpoint goes next.
- **The 50 Hz sample hold and the sensor's delay are included**: the sequence is one ESC vector
  per control period, held for the period, and the cost is taken on the published (delayed)
  estimate through the /attitude quaternion, exactly as episode_costs scores a controller.
- Each plan starts from a guess: the PID law flown on the model's true, undelayed state with
  the setpoint held (the best of several gain scalings on that plan's own objective, `_Oracle`;
  the optimiser knows the model's state, so a guess may use it). The plan's first `FREE_S`
  (4 ESC commands per period, within the ESC range) are then optimised with the rest of the
  guess held.

The optimiser is local (L-BFGS-B on |e| smoothed by SMOOTH_RAD from that guess, gradients by
forward differences flown in one batch; the optimised plan is kept only where it beats the
guess on the exact cost), so the
floor it reports is an **upper bound on the true floor**: a better optimiser could only lower
it. The noise-free
measured cost is optimised; the same sequence gives the true-attitude floor and, measured with
each held-out seed's noise (the
sensor's noise does not move an open-loop stand), the per-seed measured floor.

The optimised sequence is cached as <scenario>-<key>.npz, keyed by a hash of the scenario's
setpoints, the stand's noise-independent parameters, the warm start and these settings: read
from config/floor/ (shipped, produced by `python -m quad_experiments.floor`) or
results/cache/floor/, written to results/cache/floor/ (or --out).
"""
import hashlib
import json
import math
import sys
import time

import numpy as np
from numba import njit, prange
from scipy.optimize import minimize

from quad_attitude_control.paths import config_dir, results_dir
from quad_plant_sim import disturbance, sensor
from quad_plant_sim import model as plant
from quad_tuning import batch_eval as be

from . import seed_study

FLOOR_VERSION = 3
HORIZON_S = 2.0       # [s] planned after each cut, setpoint held
FREE_S = 0.5          # [s] free ESC commands at the start of each plan
MAX_ITER = 120        # L-BFGS-B iterations per cut
FD_STEP_US = 0.01     # [us] forward-difference step
SMOOTH_RAD = 1e-3     # [rad] |e| -> sqrt(e^2 + eps^2) - eps while optimising (then exact)
# Parameters that only shape the noise: they do not move an open-loop stand.
NOISE_ONLY = ('sensor.attitude_noise_std', 'sensor.rate_noise_std', 'sensor.vibration_attitude',
              'sensor.vibration_rate', 'sensor.noise', 'sensor.seed')
NOTE = ('The floor is the cost of an open-loop ESC sequence optimised on the plant model with '
        'a local optimiser (L-BFGS-B), replanned at each setpoint change without preview, with '
        'the 50 Hz hold and the sensor delay; it is an upper bound on the true floor (a better '
        'optimiser could only lower it). × floor = a variant\'s cost / the floor on the same '
        'score (measured: the same held-out seed\'s noise on both).')


@njit(cache=True)
def _abs(e, eps):
    return abs(e) if eps == 0.0 else math.sqrt(e * e + eps * eps) - eps


@njit(cache=True)
def _open_loop_block(Pp, Dp, X, S, rng, U, R, n_sub, h, ts, roundtrip, eps, J_meas, J_true):
    m = U.shape[0]
    y = np.empty((m, 3))
    ydot = np.empty((m, 3))
    esc = np.empty((m, 4))
    d = np.zeros((m, 3))
    for k in range(R.shape[0]):
        for i in range(m):
            t0 = abs(R[k, 0] - X[i, plant.X_ROLL])
            t1 = abs(R[k, 1] - X[i, plant.X_PITCH])
            t2 = abs(be._wrap(R[k, 2] - X[i, plant.X_YAW]))
            J_true[i] += (t0 + t1 + t2) * ts * be.RAD2DEG
        sensor.sensor_sample(Pp, X, S, rng, y, ydot)
        if roundtrip:
            be._message_roundtrip(y, m)
        for i in range(m):
            e0 = _abs(R[k, 0] - y[i, 0], eps)
            e1 = _abs(R[k, 1] - y[i, 1], eps)
            e2 = _abs(be._wrap(R[k, 2] - y[i, 2]), eps)
            J_meas[i] += (e0 + e1 + e2) * ts * be.RAD2DEG
            for j in range(4):
                esc[i, j] = U[i, k, j]
        disturbance.disturbance_at(Dp, X[0, plant.X_TIME], d)
        plant.plant_advance(Pp, X, esc, d, n_sub, h)


@njit(cache=True, parallel=True)
def open_loop_costs(Pp, Dp, X, S, rng, U, R, n_sub, h, ts, roundtrip, eps, block, J_meas,
                    J_true):
    """
    Fly N open-loop ESC sequences U [N, K, 4] [us] through setpoints R [K, 3] [rad].

    Pp, Dp, X, S, rng: [N, ...] start of each row (X, S, rng advanced in place, so the caller
    can chain plans). eps [rad] > 0 smooths |e| to sqrt(e^2 + eps^2) - eps on the measured
    score (the optimiser's objective); eps = 0 is Eq. (38) itself. Adds Eq. (38) [deg s] on
    the measured estimate to J_meas [N] and on the true attitude to J_true [N], in
    episode_costs' order (sample, score, hold the command).
    """
    n = U.shape[0]
    nb = (n + block - 1) // block
    for b in prange(nb):
        a = b * block
        z = min(a + block, n)
        _open_loop_block(Pp[a:z], Dp[a:z], X[a:z], S[a:z], rng[a:z], U[a:z], R, n_sub, h, ts,
                         roundtrip, eps, J_meas[a:z], J_true[a:z])


def cuts(scenario, params):
    """
    Return the sample indices where a plan starts, and K.

    0, every setpoint change, every disturbance onset, and every HORIZON_S within a longer hold.
    """
    K = scenario.n_samples
    times = [t for t, _ in scenario.setpoint_changes()]
    for key in ('disturbance.step_time_s', 'disturbance.gust_start_s'):
        if params.get(key, -1.0) >= 0.0:
            times.append(float(params[key]))
    idx = sorted({int(round(t * scenario.rate_hz)) for t in times} | {0})
    idx = [k for k in idx if k < K] + [K]
    # a long hold is replanned every HORIZON_S (from the state reached; still no preview)
    n_plan = int(round(HORIZON_S * scenario.rate_hz))
    out = []
    for a, z in zip(idx, idx[1:]):
        out += list(range(a, z, n_plan))
    return out + [K]


class _Plan:
    """The objective of one cut: free commands [F, 4] -> noise-free measured J over the plan."""

    def __init__(self, stand, r, n_plan, n_free, tail, ts, block=34):
        self.stand, self.n_plan, self.n_free, self.tail = stand, n_plan, n_free, tail
        self.R = np.ascontiguousarray(np.repeat(r[None, :], n_plan, axis=0))
        self.ts, self.block = ts, block
        self.eps = 0.0

    def sequences(self, rows):
        U = np.repeat(self.tail[None], rows.shape[0], axis=0)
        U[:, :self.n_free] = rows.reshape(rows.shape[0], self.n_free, 4)
        return U

    def costs(self, rows):
        n = rows.shape[0]
        st = self.stand
        rep = lambda a: np.ascontiguousarray(np.repeat(a, n, axis=0))  # noqa: E731
        Jm, Jt = np.zeros(n), np.zeros(n)
        open_loop_costs(rep(st['Pp']), rep(st['Dp']), rep(st['X']), rep(st['S']),
                        np.repeat(st['rng'], n), self.sequences(rows), self.R, st['n_sub'],
                        st['h'], self.ts, True, self.eps, self.block, Jm, Jt)
        return Jm

    def fun_grad(self, u):
        rows = np.repeat(u[None, :], u.size + 1, axis=0)
        rows[1:] += FD_STEP_US * np.eye(u.size)
        J = self.costs(rows)
        return J[0], (J[1:] - J[0]) / FD_STEP_US


def _stand_state(params):
    st = seed_study.Stand(params, n=1)
    return {'Pp': st.Pp, 'Dp': st.Dp, 'X': st.X.copy(), 'S': st.S.copy(), 'rng': st.rng.copy(),
            'n_sub': st.substeps_per_step, 'h': st.h}, float(st.hover_esc_us()[0])


ORACLE_GAINS = [(gp, gd) for gp in (2.0, 3.0, 4.0, 6.0, 8.0) for gd in (1.5, 2.0, 3.0, 4.0, 6.0)]


def _oracle_rows():
    """
    Return the guess laws: the PID (config/tuned/pid.yaml, else its preset) with Kp, Kd scaled.

    One parameter dict per (gp, gd) of ORACLE_GAINS.
    """
    from .gains import gains
    base = gains('pid')[0]
    base.pop('variant', None)
    rows = []
    for gp, gd in ORACLE_GAINS:
        row = dict(base)
        for axis in ('roll', 'pitch', 'yaw'):
            row[f'{axis}.pid_kp'] = base[f'{axis}.pid_kp'] * gp
            row[f'{axis}.pid_kd'] = base[f'{axis}.pid_kd'] * gd
        rows.append(row)
    return rows


class _Oracle:
    """
    The plans' first guess: a PID law flown on the model's true state with the setpoint held.

    The optimiser knows the model's state, so a guess may use it (no delay, no noise). Each
    plan flies every gain scaling of ORACLE_GAINS from its own start state with its own held
    setpoint and keeps the one whose commands cost least on the plan's objective: nothing
    depends on a later setpoint.
    """

    def __init__(self, scenario, params):
        from quad_attitude_control.law import AttitudeLaw
        self.rows = [dict(r, rate_hz=scenario.rate_hz) for r in _oracle_rows()]
        self.law = AttitudeLaw
        self.stand = seed_study.Stand(dict(params, **{'sensor.noise': False,
                                                      'sensor.delay_samples': 0}), n=1)
        self.chosen = []

    def _fly(self, row, state, r, n_plan):
        ctrl = self.law('pid', row)
        self.stand.X[:] = state['X']
        U = np.empty((n_plan, 4))
        for k in range(n_plan):
            att, rates = self.stand.measure()
            U[k] = ctrl.step(r, att[0], rates[0])
            self.stand.advance(U[k])
        return U

    def plan(self, state, r, n_plan, ts):
        """Return the best guess law's commands [n_plan, 4] [us] from `state` with r held."""
        U = np.stack([self._fly(row, state, r, n_plan) for row in self.rows])
        n = U.shape[0]
        rep = lambda a: np.ascontiguousarray(np.repeat(a, n, axis=0))  # noqa: E731
        Jm, Jt = np.zeros(n), np.zeros(n)
        R = np.ascontiguousarray(np.repeat(r[None, :], n_plan, axis=0))
        open_loop_costs(rep(state['Pp']), rep(state['Dp']), rep(state['X']), rep(state['S']),
                        np.repeat(state['rng'], n), U, R, state['n_sub'], state['h'], ts, True,
                        0.0, 8, Jm, Jt)
        i = int(np.argmin(Jm))
        self.chosen.append(ORACLE_GAINS[i])
        return U[i]


def optimise(scenario, params, max_iter=MAX_ITER, progress=sys.stderr):
    """
    Return (U [K, 4] us, info): the no-preview open-loop sequence of a scenario + stand.

    At each cut the oracle (_Oracle) plans HORIZON_S with the cut's setpoint held; L-BFGS-B
    then optimises the plan's first FREE_S (the rest of the plan stays the oracle's), and the
    better of the two on the exact cost is flown to the next cut. A plan sees only the setpoint
    of its cut.
    """
    quiet = dict(params, **{'sensor.noise': False})
    state, _ = _stand_state(quiet)
    oracle = _Oracle(scenario, quiet)
    R = scenario.setpoints(scenario.sample_times())
    ts = scenario.dt
    n_plan = int(round(HORIZON_S * scenario.rate_hz))
    n_free = int(round(FREE_S * scenario.rate_hz))
    lo = float(quiet.get('esc.min_us', 1000.0))
    hi = float(quiet.get('esc.max_us', 2000.0))
    marks = cuts(scenario, quiet)
    U = np.empty((scenario.n_samples, 4))
    start = time.monotonic()
    for c, (a, z) in enumerate(zip(marks, marks[1:])):
        guess = np.clip(oracle.plan(state, R[a], n_plan, ts), lo, hi)
        plan = _Plan(state, R[a], n_plan, n_free, guess, ts)
        x0 = guess[:n_free].ravel().copy()
        plan.eps = SMOOTH_RAD
        res = minimize(plan.fun_grad, x0, jac=True, method='L-BFGS-B',
                       bounds=[(lo, hi)] * x0.size, options={'maxiter': max_iter})
        plan.eps = 0.0
        best = res.x if plan.costs(res.x[None])[0] <= plan.costs(x0[None])[0] else x0
        U[a:z] = plan.sequences(best[None, :])[0][:z - a]
        # fly the plan up to the next cut: the state the next plan starts from
        Jm, Jt = np.zeros(1), np.zeros(1)
        open_loop_costs(state['Pp'], state['Dp'], state['X'], state['S'], state['rng'],
                        np.ascontiguousarray(U[None, a:z]), np.ascontiguousarray(R[a:z]),
                        state['n_sub'], state['h'], ts, True, 0.0, 1, Jm, Jt)
        progress.write(f'  floor {scenario.name}: plan {c + 1}/{len(marks) - 1} at '
                       f'{a * ts:5.2f} s: J {Jm[0]:.3f} deg s to the next cut ({res.nit} '
                       f'iterations, {time.monotonic() - start:.0f} s)\n')
        progress.flush()
    info = {'cuts_s': [k * ts for k in marks[:-1]], 'seconds': time.monotonic() - start,
            'warm_start': 'pid law on the true state, (Kp, Kd) scaling per plan: '
                          + ', '.join(f'{gp:g}/{gd:g}' for gp, gd in oracle.chosen)}
    return U, info


def evaluate(scenario, params, U, seeds):
    """Return the floor figures of sequence U: noise-free, true and per-seed measured J."""
    R = np.ascontiguousarray(scenario.setpoints(scenario.sample_times()))

    def fly(p, rows):
        n = len(rows)
        st = seed_study.seed_stands(p, rows)
        Jm, Jt = np.zeros(n), np.zeros(n)
        open_loop_costs(st.Pp, st.Dp, st.X, st.S, st.rng,
                        np.ascontiguousarray(np.repeat(U[None], n, axis=0)), R, st.n_sub, st.h,
                        scenario.dt, True, 0.0, 4, Jm, Jt)
        return Jm, Jt

    clean_m, clean_t = fly(dict(params, **{'sensor.noise': False}), [0])
    meas, _ = fly(params, seeds) if params.get('sensor.noise', True) else (
        np.repeat(clean_m, len(seeds)), None)
    return {'noise_free': float(clean_m[0]), 'true': float(clean_t[0]),
            'measured_per_seed': [float(v) for v in meas], 'seeds': list(seeds)}


def cache_key(scenario, params):
    """
    Return the hash of what the floor's sequence depends on (setpoints, stand, settings).

    Not the warm start: it only helps the optimiser (re-tuned gains keep the cached floor;
    `--refresh` plans again from the new best controller).
    """
    R = scenario.setpoints(scenario.sample_times())
    stand = {k: v for k, v in sorted(params.items()) if k not in NOISE_ONLY}
    doc = {'version': FLOOR_VERSION, 'horizon_s': HORIZON_S, 'free_s': FREE_S,
           'max_iter': MAX_ITER, 'fd': FD_STEP_US, 'smooth': SMOOTH_RAD, 'stand': stand,
           'rate_hz': scenario.rate_hz}
    h = hashlib.sha256(json.dumps(doc, sort_keys=True, default=float).encode())
    h.update(np.ascontiguousarray(R).tobytes())
    return h.hexdigest()[:16]


def floor(scenario, params, seeds, cache_dir=None, progress=sys.stderr, refresh=False,
          only_cached=False):
    """
    Return the floor of a scenario + stand (flat params as seed_study.scenario_stand_params).

    only_cached: return None instead of computing a floor that is in no cache (minutes).

    {'scenario', 'true', 'noise_free', 'measured' (mean_ci over seeds), 'measured_per_seed',
    'seeds', 'method', 'note', 'key', 'cache', 'cached'}; all J in deg s.
    """
    from .stats import mean_ci
    cache_dir = results_dir() / 'cache' / 'floor' if cache_dir is None else cache_dir
    key = cache_key(scenario, params)
    name = f'{scenario.name}-{key}.npz'
    shipped = config_dir() / 'floor' / name
    path = shipped if shipped.exists() and not refresh else cache_dir / name
    cached = path.exists() and not refresh
    if only_cached and not cached:
        return None
    if cached:
        with np.load(path) as doc:
            U, info = doc['U'], json.loads(str(doc['info']))
    else:
        progress.write(f'Computing the floor of {scenario.name} (1-4 min; cached '
                       f'afterwards in {path}) ...\n')
        U, info = optimise(scenario, params, progress=progress)
        cache_dir.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix('.tmp.npz')
        np.savez(tmp, U=U, info=json.dumps(info))
        tmp.replace(path)
    out = evaluate(scenario, params, U, seeds)
    out.update(scenario=scenario.name, measured=mean_ci(out['measured_per_seed']),
               method=f'open loop, L-BFGS-B, replanned at {len(info["cuts_s"])} cuts, '
                      f'no preview; upper bound',
               note=NOTE, key=key, cache=str(path), cached=cached, cuts_s=info['cuts_s'],
               warm_start=info.get('warm_start'))
    return out


def main(argv=None):
    """Compute (or read from the cache) the floor of a scenario + stand and print it."""
    import argparse
    from pathlib import Path

    from quad_scenarios.scenario import load_scenario
    parser = argparse.ArgumentParser(prog='python -m quad_experiments.floor',
                                     description=__doc__.strip().splitlines()[0])
    parser.add_argument('--scenario', default='pulse')
    parser.add_argument('--plant-params', type=Path, default=None,
                        help='a plant_sim parameter file (default: config/plant_sim.yaml)')
    parser.add_argument('--seeds', type=int, default=seed_study.DEFAULT_SEEDS)
    parser.add_argument('--out', type=Path, default=None,
                        help='cache folder (default: results/cache/floor; config/floor ships it)')
    parser.add_argument('--refresh', action='store_true',
                        help='plan again even if a cached floor exists (e.g. after re-tuning)')
    args = parser.parse_args(argv)
    scenario = load_scenario(args.scenario)
    params = seed_study.scenario_stand_params(scenario, seed_study.plant_file_params(
        args.plant_params))
    out = floor(scenario, params, seed_study.held_out_seeds(args.seeds), args.out,
                refresh=args.refresh)
    print(f"floor of {scenario.name}: true attitude {out['true']:.3f} deg s, noise-free "
          f"{out['noise_free']:.3f} deg s, measured {out['measured']['mean']:.3f} ± "
          f"{out['measured']['half']:.3f} deg s over {len(out['seeds'])} held-out seeds "
          f"({'cached' if out['cached'] else 'computed'}: {out['cache']})")
    print(NOTE)
    return 0


if __name__ == '__main__':
    sys.exit(main())
