"""
Batch evaluator: the whole pack on the scenario at once, controller + plant in one numba loop.

One compiled episode loop (DESIGN §7, §10): the batch is cut into blocks that numba's prange
spreads over the threads; inside a block the loop is step-major (for every control step: the
sensor sample, the controller's `law_step_t` on the block, the plant's `plant_advance` on the
block), so the candidates of a block advance together. The cost of Eq. (38),
J = IAE_roll + IAE_pitch + IAE_yaw [deg s] (Eq. (41) on the sampled error, as
quad_scenarios.metrics computes it from a recorded episode), accumulates inside the loop: no
[N, K, 3] trajectory is stored.

A candidate whose episode turns non-finite, or that rests on a roll/pitch stop longer than
`stop_limit_s`, gets the finite penalty PENALTY + its IAE so far (DESIGN §6: a candidate that
leaves the envelope). The same controller and plant kernels serve the nodes, so this path is
the graph path without the messages; `evaluate_reference` steps the same candidates one sample
at a time through Python calls (the naive path the tests compare with).
"""
import math

import numba
import numpy as np
from numba import njit, prange

from quad_attitude_control import interface as itf
from quad_attitude_control import packing
from quad_attitude_control import variants as law
from quad_plant_sim import disturbance, sensor
from quad_plant_sim import model as plant

from quad_scenarios import metrics

AXES = ('roll', 'pitch', 'yaw')

PENALTY = metrics.PENALTY_COST   # [deg s], a candidate that leaves the envelope
PRUNE_MARGIN = 1e-12     # relative: a candidate stops only this far above its bound
RAD2DEG = 180.0 / math.pi
BLOCK = 150              # candidates per block (DESIGN §10: ~150 per block over 2 threads)
MIN_BLOCK = 8            # a batch is split over the threads only into blocks this large


# The attitude as the controller node receives it: /attitude carries a quaternion, so the
# measured Euler angles pass euler -> quaternion -> euler (interface.py's own functions, compiled).
_to_quaternion = njit(cache=True)(itf.euler_to_quaternion)
_to_euler = njit(cache=True)(itf.quaternion_to_euler)


@njit(cache=True)
def _message_roundtrip(y, n):
    for i in range(n):
        x, q1, q2, w = _to_quaternion(y[i, 0], y[i, 1], y[i, 2])
        y[i, 0], y[i, 1], y[i, 2] = _to_euler(x, q1, q2, w)


@njit(cache=True, inline='always')
def _wrap(a):
    return a - 2.0 * math.pi * math.floor((a + math.pi) / (2.0 * math.pi))


ST_DONE, ST_BOUNDED, ST_PINNED, ST_NONFINITE = 0, 1, 2, 3


@njit(cache=True)
def _swap_rows(A, i, j):
    for c in range(A.shape[1]):
        A[i, c], A[j, c] = A[j, c], A[i, c]


@njit(cache=True)
def _swap_cols(A, i, j):
    for r in range(A.shape[0]):
        A[r, i], A[r, j] = A[r, j], A[r, i]


@njit(cache=True)
def _finish(i, acc, X, max_on_stop, bound, final):
    """Return (status, J) of active row i, or (-1, 0) if it must keep flying."""
    finite = math.isfinite(acc[i, 0])
    for j in range(plant.NX):
        finite = finite and math.isfinite(X[i, j])
    if not finite:
        return ST_NONFINITE, PENALTY
    if acc[i, 1] > max_on_stop:
        return ST_PINNED, PENALTY
    if acc[i, 0] > bound:
        return ST_BOUNDED, acc[i, 0]
    if final:
        return ST_DONE, acc[i, 0]
    return -1, 0.0


@njit(cache=True)
def _episode_block(variant, P, Pp, Dp, X, S, rng, noise, R, n_sub, h, ts, stop_rad,
                   max_on_stop, bound, check_every, roundtrip, out, status):
    """
    Fly one block of candidates (rows owned by this call) through the episode.

    Per step, as the lockstep graph does: sensor sample -> law_step_t -> IAE and envelope
    bookkeeping -> plant_advance with the disturbance at the current time. The sensor's draws
    come from the shared table `noise` [K, NOISE] if it has rows, else from each row's rng.
    Rows finished early (non-finite, pinned on a stop, or costlier than their bound) are swapped
    behind the active ones, so the kernels run on the first `na` rows only.
    """
    m = P.shape[0]
    K = R.shape[0]
    M = np.zeros((m, law.NM))
    law.reset_memory(P, M)
    # The controller in its candidate-innermost layout for the whole episode (law_step_t).
    PT = np.ascontiguousarray(P.T)
    MT = np.ascontiguousarray(M.T)
    no_signals = np.empty((law.NSIG, 1))
    r = np.empty((m, 3))
    y = np.empty((m, 3))
    ydot = np.empty((m, 3))
    esc = np.empty((m, 4))
    d = np.zeros((m, 3))
    acc = np.zeros((m, 2))           # IAE so far [deg s], samples on a stop
    idx = np.arange(m)
    bnd = bound.copy()
    rng2 = rng.reshape(m, 1)
    shared = noise.shape[0] > 0
    na = m
    for k in range(K):
        if shared:
            sensor.sensor_apply(Pp[:na], X[:na], S[:na], noise[k:k + 1], y[:na], ydot[:na])
        else:
            sensor.sensor_sample(Pp[:na], X[:na], S[:na], rng[:na], y[:na], ydot[:na])
        if roundtrip:
            _message_roundtrip(y, na)
        for i in range(na):
            r[i, 0], r[i, 1], r[i, 2] = R[k, 0], R[k, 1], R[k, 2]
        law.law_step_t(variant, PT, MT, na, r, y, ydot, esc, no_signals, False)
        for i in range(na):
            e0 = abs(r[i, 0] - y[i, 0])
            e1 = abs(r[i, 1] - y[i, 1])
            e2 = abs(_wrap(r[i, 2] - y[i, 2]))
            acc[i, 0] += (e0 + e1 + e2) * ts * RAD2DEG
            if abs(y[i, 0]) >= stop_rad or abs(y[i, 1]) >= stop_rad:
                acc[i, 1] += 1.0
        disturbance.disturbance_at(Dp[:na], X[0, plant.X_TIME], d[:na])
        plant.plant_advance(Pp[:na], X[:na], esc[:na], d[:na], n_sub, h)
        final = k == K - 1
        if final or (k + 1) % check_every == 0:
            i = 0
            while i < na:
                st, J = _finish(i, acc, X, max_on_stop, bnd[i], final)
                if st < 0:
                    i += 1
                    continue
                out[idx[i]] = J
                status[idx[i]] = st
                last = na - 1
                if i != last:
                    for A in (Pp, Dp, X, S, acc):
                        _swap_rows(A, i, last)
                    _swap_cols(PT, i, last)
                    _swap_cols(MT, i, last)
                    _swap_rows(rng2, i, last)
                    idx[i], idx[last] = idx[last], idx[i]
                    bnd[i], bnd[last] = bnd[last], bnd[i]
                na -= 1
            if na == 0:
                break


@njit(cache=True, parallel=True)
def episode_costs(variant, P, Pp, Dp, X0, S0, rng0, noise, R, n_sub, h, ts, stop_rad,
                  max_on_stop, bound, check_every, block, roundtrip, out, status):
    """
    Fly N candidates through the setpoints R [K, 3] [rad]; write J [N] and status [N].

    P [N, NP] controller parameters; Pp [N, NPP], Dp [N, NDP], X0 [N, NX], S0 [N, NS], rng0
    uint64[N]: plant, disturbance, state, sensor delay line and noise generators at the start.
    noise [K, NOISE]: the sensor's standard normal draws shared by every candidate (all seeded
    alike: sensor.noise_table), or [0, NOISE] to draw from each candidate's rng0.
    J is Eq. (38) [deg s]; PENALTY for a non-finite episode or more than `max_on_stop` samples
    with |roll| or |pitch| >= stop_rad (quad_scenarios.metrics.in_envelope). bound [N] [deg s]:
    a candidate whose IAE so far exceeds it (checked every `check_every` steps) stops early
    with that partial cost (status ST_BOUNDED); pass +inf for exact costs. roundtrip: pass
    the measured angles through the /attitude quaternion as the controller node receives them.
    """
    n = P.shape[0]
    nb = (n + block - 1) // block
    for b in prange(nb):
        a = b * block
        z = min(a + block, n)
        # P is only read (the block transposes it); the others are swapped and advanced.
        _episode_block(variant, P[a:z], Pp[a:z].copy(), Dp[a:z].copy(), X0[a:z].copy(),
                       S0[a:z].copy(), rng0[a:z].copy(), noise, R, n_sub, h, ts, stop_rad,
                       max_on_stop, bound[a:z], check_every, roundtrip, out[a:z],
                       status[a:z])


def blocks(n, block=BLOCK, min_block=MIN_BLOCK):
    """
    Return how many blocks `Episodes.costs` cuts n candidates into (at most `block` each).

    At least one per thread while each keeps `min_block` candidates: a batch of 120 (4 GWO
    runs, or what the bound leaves of 300 after the first members) in one block of 150 would
    fly on one of the two cores. Exact: a candidate's cost does not depend on its block.
    """
    return max(1, -(-n // block), min(numba.get_num_threads(), n // min_block))


SET_INDEX = {'NL': 0, 'NM': 1, 'NS': 2, 'Z': 3, 'PS': 4, 'PM': 5, 'PL': 6}


class Packer:
    """Write design vectors X [N, d] into the controller's packed parameters P [N, NP]."""

    def __init__(self, space, base=None):
        """Prepare the column map of `space` over a template packed from `base` + fixed."""
        params = dict(base or {})
        params.update(space.to_params(0.5 * (space.lower + space.upper)))
        params.pop('variant', None)
        self.variant_id, self.template = packing.pack_params(space.variant, params)
        cols, src, scales = [], [], []
        for i, label in enumerate(space.labels):
            for col, scale in self._targets(space, label):
                cols.append(col)
                src.append(i)
                scales.append(scale)
        self.cols, self.src, self.scales = np.array(cols), np.array(src), np.array(scales)

    @staticmethod
    def _targets(space, label):
        """Yield (column of P, factor) written by one design-vector entry."""
        if not label.startswith('mf.'):
            yield packing.COLUMNS[label], 1.0
            return
        _, scope, inp, what = label.split('.')
        kind, name = what.split('_', 1)
        k = SET_INDEX[name]
        for axis in (AXES if scope == 'all' else (scope,)):
            if kind == 'c':
                yield packing.COLUMNS[f'{axis}.mf_{inp}_centers'] + k, 1.0
            else:
                yield packing.COLUMNS[f'{axis}.mf_{inp}_sigma_upper'] + k, 1.0
                yield packing.COLUMNS[f'{axis}.mf_{inp}_sigma_lower'] + k, space.sigma_lower_ratio

    def pack(self, X):
        """Return P [N, NP] for design vectors X [N, d] (derived columns recomputed)."""
        X = np.atleast_2d(np.asarray(X, dtype=float))
        P = np.repeat(self.template, X.shape[0], axis=0)
        P[:, self.cols] = X[:, self.src] * self.scales
        packing.derive(P)
        return P


def default_plant_params():
    """Return the model parameters of config/plant_sim.yaml (flat names), or {} if absent."""
    from quad_attitude_control.paths import config_dir
    from quad_plant_sim.params import BY_NAME
    from .outputs import load_parameter_file
    path = config_dir() / 'plant_sim.yaml'
    if not path.exists():
        return {}
    return {k: v for k, v in load_parameter_file(path, 'plant_sim').items() if k in BY_NAME}


class Episodes:
    """One scenario with its stand: setpoints and the plant's start state, shared by a batch."""

    def __init__(self, scenario='pulse', plant_params=None, noise=None, roundtrip=True,
                 seed=None):
        """
        Load the scenario (name, path or Scenario) and build its stand (Stand, n = 1).

        The stand is config/plant_sim.yaml (what /plant_sim runs) unless `plant_params` (flat
        plant parameter names) is given, then the scenario's plant options, then `noise`;
        `seed` replaces sensor.seed (the noise table every candidate sees).
        `roundtrip` feeds the controller the angles as /attitude delivers them (through the
        quaternion): the candidates' costs are then those the graph gives (DESIGN §7).
        """
        from quad_plant_sim.stand import Stand
        from quad_scenarios.scenario import load_scenario
        self.scenario = load_scenario(scenario) if isinstance(scenario, str) else scenario
        if plant_params is None:
            plant_params = default_plant_params()
        params = self.scenario.plant_params(plant_params)
        params['rate_hz'] = self.scenario.rate_hz
        if noise is not None:
            params['sensor.noise'] = bool(noise)
        if seed is not None:
            params['sensor.seed'] = int(seed)
        self.plant_params = params
        self.stand = Stand(params, n=1)
        self.R = np.ascontiguousarray(self.scenario.setpoints(self.scenario.sample_times()))
        self.ts = self.scenario.dt
        # Every candidate starts from the stand's seed, so all draw the same noise: draw it once.
        self.noise = sensor.noise_table(self.stand.Pp, self.stand.rng, self.R.shape[0])
        self.roundtrip = bool(roundtrip)
        self.stop_rad = float(metrics.STOP_ANGLE_RAD - metrics.STOP_MARGIN_RAD)
        self.max_on_stop = metrics.MAX_TIME_ON_STOP_S / self.ts + 1e-9

    def costs(self, variant_id, P, bound=None, block=BLOCK, check_every=10):
        """
        Return (J [N] deg s, status [N]) of packed controllers P [N, NP] on this scenario.

        The candidates are ordered by i mod B (B blocks, `blocks`), so consecutive blocks
        interleave candidates of every run, and the blocks are scheduled one at a time to
        whichever thread is free, so blocks whose candidates stop early do not leave a thread
        idle (a candidate's result does not depend on its block: test_block_kernel.py).
        """
        n = P.shape[0]
        st = self.stand
        rep = lambda a: np.ascontiguousarray(np.repeat(a, n, axis=0))  # noqa: E731
        bound = np.full(n, np.inf) if bound is None else np.asarray(bound, dtype=float)
        nb = blocks(n, block)
        block = -(-n // nb)
        order = np.argsort(np.arange(n) % nb, kind='stable')
        out = np.empty(n)
        status = np.zeros(n, dtype=np.int64)
        with numba.parallel_chunksize(1):
            episode_costs(variant_id, np.ascontiguousarray(P[order]), rep(st.Pp), rep(st.Dp),
                          rep(st.X), rep(st.S), np.repeat(st.rng, n), self.noise, self.R,
                          st.substeps_per_step, st.h, self.ts, self.stop_rad, self.max_on_stop,
                          np.ascontiguousarray(bound[order]), check_every, block,
                          self.roundtrip, out, status)
        J = np.empty(n)
        st_out = np.empty(n, dtype=np.int64)
        J[order] = out
        st_out[order] = status
        return J, st_out

    def params_costs(self, variant, params_list, **kw):
        """Return (J, status) of full controller parameter dicts (e.g. presets) of a variant."""
        rows = [dict(p, rate_hz=self.scenario.rate_hz) for p in params_list]
        for row in rows:
            row.pop('variant', None)
        vid, P = packing.pack_params(variant, rows)
        return self.costs(vid, P, **kw)


def scenario_list(scenario):
    """Return a list of scenarios from a name, a Scenario, a comma list or a sequence."""
    if hasattr(scenario, 'members'):
        return [m.scenario for m in scenario.members]
    if isinstance(scenario, str):
        return [s.strip() for s in scenario.split(',') if s.strip()]
    if isinstance(scenario, (list, tuple)):
        return list(scenario)
    return [scenario]


def member_stands(scenario, plant_params=None):
    """
    Return [(label, Scenario or name, flat plant parameters)] of every member of `scenario`.

    A suite (quad_tuning.suite.Suite) gives its members, each on its perturbation of the stand
    `plant_params` (default config/plant_sim.yaml); anything else is `scenario_list`'s
    scenarios on `plant_params` as given (None: config/plant_sim.yaml).
    """
    if hasattr(scenario, 'members'):
        base = default_plant_params() if plant_params is None else plant_params
        return [(m.label, m.scenario, m.plant_params(base)) for m in scenario.members]
    return [(getattr(sc, 'name', sc), sc, plant_params) for sc in scenario_list(scenario)]


class BatchEvaluator:
    """
    cost(X [N, d], bound=None) -> J [N]: design vectors of one variant on a set of episodes.

    The episodes are every scenario of `scenario` (a name, a comma list, a list, or a suite:
    every member on its own stand, member_stands) flown with every noise seed of `seeds`
    (None: the stand's own seed, one table as the paper's protocol).
    J = sum over scenarios of the mean over seeds of Eq. (38) [deg s], so with one scenario it
    is on the scale of a single episode. All candidates of a call see the same seeds (common
    random numbers). With `bound`, the episodes run one after the other and a candidate stops
    as soon as its cost so far, sum J_e / K, exceeds its bound (the remaining episodes can only
    add to it); its J is then that partial sum, above the bound.

    With a finite bound the episodes fly in the order that has cut candidates soonest
    (`flight_order`: the episodes whose completed flights cost most per step first), and a
    candidate's J is still the sum in the suite's order, bit for bit what the suite's order
    gives: a candidate that flies every episode gets the same J_e in any order, and one that
    stops is above its bound either way (`PRUNE_MARGIN` keeps rounding out of that). Only
    for bounds below PENALTY / K: a candidate that fails an episode gets the PENALTY plus what
    it flew before in the suite's order, so under a larger bound (a GWO run whose leaders are
    all penalised, early on) it flies in the suite's order.
    """

    accepts_bound = True

    def __init__(self, space, scenario='pulse', plant_params=None, noise=None, base=None,
                 block=BLOCK, check_every=10, roundtrip=True, seeds=None):
        """Prepare the packer of `space` and the stand of every (scenario, seed) episode."""
        self.space = space
        self.seeds = [None] if seeds is None else [int(s) for s in seeds]
        if not self.seeds:
            raise ValueError('seeds must name at least one noise seed (or be None).')
        self.members = member_stands(scenario, plant_params)
        self.all_episodes = [Episodes(sc, pp, noise, roundtrip, seed)
                             for _, sc, pp in self.members for seed in self.seeds]
        self.episodes = self.all_episodes[0]
        rates = {ep.scenario.rate_hz for ep in self.all_episodes}
        if len(rates) != 1:
            raise ValueError(f'The scenarios of one evaluator need one rate, got {sorted(rates)}.')
        base = dict(base or {})
        base['rate_hz'] = self.episodes.scenario.rate_hz
        self.packer = Packer(space, base)
        self.block, self.check_every = block, check_every
        self.last_status = None
        self.steps = np.array([ep.R.shape[0] for ep in self.all_episodes], dtype=float)
        self.rate_sum = np.zeros(len(self.all_episodes))    # sum of J_e / steps_e, done flights
        self.rate_count = np.zeros(len(self.all_episodes))

    def __call__(self, X, bound=None):
        """Return J [N] (deg s, see the class); with `bound`, candidates above it may stop."""
        P = self.packer.pack(X)
        vid = self.packer.variant_id
        if len(self.all_episodes) == 1:
            J, self.last_status = self.episodes.costs(vid, P, bound, self.block,
                                                      self.check_every)
            return J
        if bound is None:
            J, self.last_status = self._in_order(vid, P, None)
            return J
        bound = np.asarray(bound, dtype=float)
        n = P.shape[0]
        J = np.empty(n)
        status = np.empty(n, dtype=np.int64)
        # a penalised candidate is above a bound below PENALTY / K whatever it flew before
        fast = bound < PENALTY / len(self.seeds)
        for rows, fly in ((fast, self._pruned), (~fast, self._in_order)):
            if np.any(rows):
                J[rows], status[rows] = fly(vid, np.ascontiguousarray(P[rows]), bound[rows])
        self.last_status = status
        return J

    def flight_order(self):
        """Return the episode indices, those whose done flights cost most per step first."""
        rate = self.rate_sum / np.maximum(self.rate_count, 1.0)
        return np.argsort(-rate, kind='stable')

    def _pruned(self, vid, P, bound):
        """Return (J, status): flown in `flight_order`, J summed in the suite's order."""
        k = float(len(self.seeds))
        n, ne = P.shape[0], len(self.all_episodes)
        limit = bound * k * (1.0 + PRUNE_MARGIN)
        Je = np.zeros((n, ne))
        part = np.zeros(n)
        status = np.full(n, ST_DONE, dtype=np.int64)
        live = np.arange(n)
        for e in self.flight_order():
            J, st = self.all_episodes[e].costs(vid, np.ascontiguousarray(P[live]),
                                               limit[live] - part[live], self.block,
                                               self.check_every)
            Je[live, e] = J
            part[live] += J
            status[live] = np.where(st != ST_DONE, st, status[live])
            done = st == ST_DONE
            self.rate_sum[e] += float(np.sum(J[done])) / self.steps[e]
            self.rate_count[e] += float(np.sum(done))
            live = live[done]
            if live.size == 0:
                break
        total = np.zeros(n)
        for e in range(ne):                  # the suite's order: the J of the class, bit for bit
            total += Je[:, e]
        J = total / k
        cut = status != ST_DONE
        J[cut] = np.maximum(part[cut] / k, np.nextafter(bound[cut], np.inf))
        return J, status

    def _in_order(self, vid, P, bound):
        """Return (J [N], status [N]) with the episodes flown in the suite's order."""
        k = float(len(self.seeds))
        n = P.shape[0]
        total = np.zeros(n)
        status = np.full(n, ST_DONE, dtype=np.int64)
        live = np.arange(n)
        for ep in self.all_episodes:
            b = None if bound is None else np.asarray(bound, dtype=float)[live] * k - total[live]
            J, st = ep.costs(vid, np.ascontiguousarray(P[live]), b, self.block,
                             self.check_every)
            total[live] += J
            status[live] = np.where(st != ST_DONE, st, status[live])
            live = live[st == ST_DONE]
            if live.size == 0:
                break
        return total / k, status


def reference_episode(variant, params, scenario='pulse', plant_params=None, noise=None,
                      roundtrip=True):
    """
    Fly one candidate sample by sample through the Python classes (AttitudeLaw + Stand).

    The naive path: per step `Stand.measure`, `AttitudeLaw.step`, `Stand.advance`, exactly as
    the lockstep graph orders them. Returns {'J', 'y' [K, 3], 'r' [K, 3], 'err' [K, 3]} with
    J from quad_scenarios.metrics (Eq. (38), envelope penalty included).
    """
    from quad_attitude_control.law import AttitudeLaw
    ep = Episodes(scenario, plant_params, noise)
    row = dict(params, rate_hz=ep.scenario.rate_hz)
    row.pop('variant', None)
    ctrl = AttitudeLaw(variant, row)
    stand = ep.stand
    stand.reset()
    K = ep.R.shape[0]
    y = np.empty((K, 3))
    for k in range(K):
        att, rates = stand.measure()
        if roundtrip:
            att[0] = itf.quaternion_to_euler(*itf.euler_to_quaternion(*att[0]))
        y[k] = att[0]
        esc = ctrl.step(ep.R[k], att[0], rates[0])
        stand.advance(esc)
    err = ep.R - y
    err[:, 2] = (err[:, 2] + np.pi) % (2.0 * np.pi) - np.pi
    valid = metrics.in_envelope(y, ep.ts)
    return {'J': float(metrics.cost(err, ep.ts, valid)), 'y': y, 'r': ep.R, 'err': err}
