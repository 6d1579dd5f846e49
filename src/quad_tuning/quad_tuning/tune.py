"""
Tune the controllers with GWO (Eqs. (30)-(37)) on the cost of Eq. (38): two protocols.

``python -m quad_tuning.tune --variant all``                 the generalising protocol (default)
``python -m quad_tuning.tune --variant all --protocol paper``  the paper's (Section 4)

`paper`: 30 runs x 30 agents x 100 iterations on `pulse` with one noise table (the stand's seed),
as the paper did. `robust` (DESIGN §7, "Tuning that generalises"): every candidate is scored on K
training noise seeds (TRAIN_SEEDS, common to all candidates); the PID baseline is tuned first and
one wolf of every it2_fopid run starts at its equivalent point (design.pid_equivalent: a GWO from
random wolves alone ended at 3x the PID's cost on the training suite); the larger variants start
one wolf of every run at their nested it2_fopid point (tuned first in the same study, or --nested)
and, for adaptive_it2_nl_fopid, at the nested points of it2_nl_fopid and adaptive_it2_fopid tuned
before it (design.CONTAINS), and run half the GWO iterations; a batched pattern search with
combined moves refines the three best distinct run bests, so a larger variant never ends worse than
those points; the chosen set must stay well-behaved over 10 minutes of repeated pulses
(quad_tuning.longrun) or it is not written. Both write, per variant, the tuned parameter file, the
statistics over runs, convergence curves and figures, and across variants the Wilcoxon rank-sum
p-values (quad_tuning.outputs), to results/tuning/<UTC time>/ unless --out names a folder
(config/tuned only when asked for). All runs of a variant advance in lockstep, so each iteration is
one evaluator call on runs x agents candidates.
"""
import argparse
import json
import os
import shlex
import sys
import time
from pathlib import Path

import numpy as np

from . import gwo, outputs
from .rates import format_rate
from .design import CONTAINS, FUZZY_VARIANTS, load_space, pid_equivalent, VARIANTS
from .vector_width import use_wide_vectors


def parse_variants(text):
    """Return the list of variants named by `text` ('all', 'fuzzy' or comma-separated names)."""
    if text == 'all':
        return list(VARIANTS)
    if text == 'fuzzy':
        return list(FUZZY_VARIANTS)
    names = [v.strip() for v in text.split(',') if v.strip()]
    for name in names:
        if name not in VARIANTS:
            raise ValueError(f'Unknown variant {name!r}; use all, fuzzy or one of '
                             f'{", ".join(VARIANTS)}.')
    if not names:
        raise ValueError('No variant given; use all, fuzzy or a variant name.')
    return names


class Progress:
    """One status line per iteration: iteration, best cost, evaluations/s, time left."""

    def __init__(self, label, iterations, stream=sys.stderr, every_s=1.0, sink=None):
        """Report to `stream` (or call `sink(text)`) at most every `every_s` seconds."""
        self.label, self.iterations, self.stream, self.every_s = label, iterations, stream, every_s
        self.sink = sink
        self.start = time.monotonic()
        self.last = -1e9

    def __call__(self, t, best, evaluations):
        """Report iteration t (0-based) with the runs' best costs and the evaluations so far."""
        now = time.monotonic()
        if now - self.last < self.every_s and t + 1 < self.iterations:
            return
        self.last = now
        elapsed = max(now - self.start, 1e-9)
        left = elapsed / (t + 1) * (self.iterations - t - 1)
        text = (f'{self.label}: iteration {t + 1}/{self.iterations}  best J {np.min(best):.4g}'
                f'  median J {np.median(best):.4g}  {format_rate(evaluations / elapsed)} eval/s'
                f'  {left:.0f} s left')
        if self.sink is not None:
            self.sink(text)
        else:
            end = '\n' if t + 1 == self.iterations else '\r'
            print(text.ljust(110), end=end, file=self.stream, flush=True)


def code_commit():
    """Return $QUAD_CODE_COMMIT or the git commit of the source tree (None if unknown)."""
    import os
    import subprocess
    if os.environ.get('QUAD_CODE_COMMIT'):
        return os.environ['QUAD_CODE_COMMIT']
    try:
        out = subprocess.run(['git', 'rev-parse', 'HEAD'], capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parent, timeout=5)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() or None


def _threads():
    import numba
    return int(numba.get_num_threads())


# Noise seeds (sensor.seed): training seeds are 1..K; figures are reported on seeds the tuner
# never trains on (experiments.compare uses HELDOUT_SEED0 + i); the long-run acceptance flight
# uses ACCEPT_SEED.
HELDOUT_SEED0 = 1000
HELDOUT_SEEDS = 30
ACCEPT_SEED = 500
VALIDATION_SEED0 = 100
PROTOCOLS = {
    'paper': {'agents': 30, 'iterations': 100, 'runs': 30, 'train_seeds': 0, 'warm_start': False,
              'warm_fraction': 1.0, 'refine_iterations': 0, 'accept': False,
              'validation_seeds': 0, 'suite': None, 'validation_suite': None},
    'robust': {'agents': 30, 'iterations': 60, 'runs': 10, 'train_seeds': 2, 'warm_start': True,
               'warm_fraction': 0.5, 'refine_iterations': 30, 'accept': True,
               'validation_seeds': 8, 'suite': 'train', 'validation_suite': 'validation'},
}
# Why the robust protocol runs 10 GWO runs (the paper 30): a candidate flies the 7 members of
# the training suite (82 s of flight per seed) instead of one 30 s pulse, 2.7x the work; the
# protocol's job is one good set per variant (the refinement and the acceptance pick it), not
# statistics over runs, so the runs pay for the suite inside the 10-minute budget.
# Why the robust protocol gives a warm-started variant half the GWO iterations: in the study of
# cca0500 (60 iterations each) the median run of every warm-started variant never left the
# nested point, and GWO gained 0.17-0.29 deg s over it, against 0.49-0.88 for the refinement
# that followed; the iterations go to the combined-move refinement (see refine) instead.


def make_evaluator(kind, space, scenario, **options):
    """Return cost(X[M, d]) -> J[M] of the `batch` or `graph` evaluator."""
    if kind == 'batch':
        from .batch_eval import BatchEvaluator
        return BatchEvaluator(space, scenario, **options)
    if kind == 'graph':
        from .graph_eval import GraphEvaluator
        options.pop('seeds', None)
        options.pop('plant_params', None)
        return GraphEvaluator(space, scenario, **options)
    raise ValueError(f'Unknown evaluator {kind!r}; use batch or graph.')


def tune_variant(space, cost, agents, iterations, runs, seed, schedule='quadratic',
                 progress=None, initial=None):
    """
    Run `runs` GWO runs of one variant in lockstep; return (GwoResult, seconds, cpu_seconds).

    cpu_seconds is the process CPU time of the study (all threads): on a shared machine it
    tells the wall time what share of the cores the study had. `initial` [m, d]: warm-start
    positions (the first m wolves of every run).
    """
    start = time.monotonic()
    cpu = time.process_time()
    result = gwo.minimize(cost, space.lower, space.upper, agents=agents, iterations=iterations,
                          runs=runs, seed=seed, schedule=schedule, callback=progress,
                          bounded=getattr(cost, 'accepts_bound', False), initial=initial)
    return result, time.monotonic() - start, time.process_time() - cpu


def _costs(cost, X, bound):
    return np.asarray(cost(X, bound) if getattr(cost, 'accepts_bound', False) else cost(X),
                      dtype=float)


class KnownCosts:
    """
    cost(X, bound) that flies only the rows whose exact cost it does not know yet.

    A row equal (bit for bit) to one whose exact cost was seen gets that cost without a
    flight: the evaluator is deterministic, a candidate's cost does not depend on the batch
    it flies in, and a cost at or below its bound is exact (the bound only stops candidates
    above it). In the refinement that is every probe clipped back onto its start (a
    coordinate on its bound: the nested points have 20-23 there) and a probe back onto the
    point a start just left. `reused` counts the rows answered so, `flown` the others.
    """

    def __init__(self, cost, x=(), j=()):
        """Wrap `cost` (cost(X) or, with accepts_bound, cost(X, bound)); x [m, d], j [m] known."""
        self.cost = cost
        self.known = {}
        self.reused = self.flown = 0
        for xi, ji in zip(x, j):
            self.remember(xi, ji)

    def remember(self, x, j):
        """Record the exact cost j of the design vector x."""
        self.known[np.asarray(x, dtype=float).tobytes()] = float(j)

    def __call__(self, X, bound):
        """Return J [M] of X [M, d]; rows with J <= bound are exact, the others above it."""
        X = np.asarray(X, dtype=float)
        bound = np.asarray(bound, dtype=float)
        J = np.empty(X.shape[0])
        keys = [row.tobytes() for row in X]
        fly = [i for i, k in enumerate(keys) if k not in self.known]
        for i, k in enumerate(keys):
            if k in self.known:
                J[i] = self.known[k]
        self.reused += X.shape[0] - len(fly)
        self.flown += len(fly)
        if fly:
            J[fly] = _costs(self.cost, X[fly], bound[fly])
            for i in fly:
                if J[i] <= bound[i]:
                    self.known[keys[i]] = float(J[i])
        return J


def refine(cost, space, starts, costs, iterations, step=0.05, min_step=0.05 / 64,
           progress=None, multiples=(1.0, 2.0, 4.0), stats=None):
    """
    Batched pattern search from the rows of `starts` [m, d] with costs [m]; return (x, J, n).

    Every iteration probes each active start at +-step x span along every coordinate (2 d
    probes per start, one evaluator call for all), then along the combined move: every
    coordinate whose better probe improved, at once, at `multiples` x step (one more call,
    len(multiples) points per start). A start moves to the best point of the two calls if it
    is better (a combined move at the largest multiple also doubles its step, up to 0.25)
    and halves its step otherwise; a start whose step falls below `min_step` has converged
    (no coordinate move of that size improves it) and is no longer probed. Stops after
    `iterations` or when every start has converged; n is the iterations run.
    Deterministic; costs never increase.

    Why the combined move: a plain compass search moves one coordinate per iteration, so
    in 45 to 93 dimensions 100 iterations move at most 100 coordinates once. Measured on the
    committed GWO bests (K = 2 seeds, 2-core VM, quiet): it2_fopid 26.53 -> 25.03 deg s in
    100 plain iterations (71 s), -> 24.33 in 30 combined ones (24 s) and 24.08 in 100;
    adaptive_it2_nl_fopid 24.86 -> 23.99 in 100 plain iterations (182 s) or 40 combined (78 s).

    A probe whose exact cost is known (the start itself, when the clip puts the probe back on
    it) is not flown again (KnownCosts): the same search, fewer flights. `stats` (a dict), if
    given, gets 'flown' and 'reused' (probes answered without a flight).
    """
    x = np.array(starts, dtype=float, ndmin=2)
    j = np.array(costs, dtype=float, ndmin=1)
    known = KnownCosts(cost, x, j)
    m, d = x.shape
    span = space.upper - space.lower
    steps = np.full(m, float(step))
    eye = np.eye(d)
    mult = np.asarray(multiples, dtype=float)
    done = 0
    evaluations = 0
    for t in range(iterations):
        act = np.flatnonzero(steps >= min_step)
        if act.size == 0:
            break
        a = act.size
        delta = steps[act, None, None] * span * eye
        probes = np.clip(np.concatenate([x[act, None, :] + delta, x[act, None, :] - delta],
                                        axis=1), space.lower, space.upper)
        pj = known(probes.reshape(a * 2 * d, d), np.repeat(j[act], 2 * d)).reshape(a, 2 * d)
        plus, minus, now = pj[:, :d], pj[:, d:], j[act, None]
        sign = np.where((plus < now) & (plus <= minus), 1.0,
                        np.where((minus < now) & (minus < plus), -1.0, 0.0))
        move = steps[act, None] * span * sign                                  # [a, d]
        combined = np.clip(x[act, None, :] + mult[None, :, None] * move[:, None, :],
                           space.lower, space.upper)                          # [a, k, d]
        cj = known(combined.reshape(a * mult.size, d),
                   np.repeat(j[act], mult.size)).reshape(a, mult.size)
        evaluations += a * (2 * d + mult.size)
        for k, i in enumerate(act):
            bp, bc = int(np.argmin(pj[k])), int(np.argmin(cj[k]))
            if cj[k, bc] <= pj[k, bp] and cj[k, bc] < j[i]:
                x[i], j[i] = combined[k, bc], cj[k, bc]
                if bc == mult.size - 1:
                    steps[i] = min(2.0 * steps[i], max(0.25, float(step)))
            elif pj[k, bp] < j[i]:
                x[i], j[i] = probes[k, bp], pj[k, bp]
            else:
                steps[i] *= 0.5
        done = t + 1
        if progress is not None:
            progress(t, j, evaluations)
    if stats is not None:
        stats.update(flown=known.flown, reused=known.reused)
    return x, j, done


def distinct_best(x, costs, n):
    """Return the indices of the `n` lowest costs with pairwise distinct rows of `x`."""
    chosen = []
    for i in np.argsort(costs, kind='stable'):
        if all(not np.array_equal(x[i], x[k]) for k in chosen):
            chosen.append(int(i))
        if len(chosen) == n:
            break
    return np.array(chosen, dtype=int)


def convergence(curves):
    """Return the best-so-far change over the last 25 % of iterations, per run and overall."""
    curves = np.asarray(curves, dtype=float)
    t = curves.shape[1]
    q = max(0, int(round(0.75 * t)) - 1)
    change = curves[:, q] - curves[:, -1]
    return {'from_iteration': q + 1, 'to_iteration': t,
            'change_per_run': [float(c) for c in change],
            'median': float(np.median(change)), 'max': float(np.max(change)),
            'runs_improving_over_0_5': int(np.sum(change > 0.5))}


def machine():
    """Return what the figures depend on: CPU model, cores, load and the cumulative steal."""
    info = {'cores': os.cpu_count(), 'load_average': [round(x, 2) for x in os.getloadavg()]}
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                info['cpu'] = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    return info


def _steal_ticks():
    try:
        fields = Path('/proc/stat').read_text().splitlines()[0].split()[1:]
        ticks = [int(f) for f in fields]
        return ticks[7], sum(ticks)
    except (OSError, IndexError, ValueError):
        return 0, 0


def nested_start(space, params, source='it2_fopid'):
    """Return (vector, exact?) of `source`'s nested point in `space` (clipped to its box)."""
    from .design import nested_params
    x = space.from_params(nested_params(space.variant, params, source))
    clipped = space.clip(x)
    return clipped, bool(np.array_equal(clipped, x))


def variant_summary(space, result, seconds, settings, cpu_seconds=float('nan')):
    """Return the JSON summary of one variant's study."""
    best_run = int(np.argmin(result.best_cost))
    run_rows = []
    for r, idx in enumerate(result.run_indices):
        run_rows.append({
            'run_index': int(idx), 'seed_entropy': int(result.seed), 'spawn_key': [int(idx)],
            'best_cost': float(result.best_cost[r]),
            'best_vector': [float(v) for v in result.best_x[r]]})
    return {
        'variant': space.variant, 'cost': 'J = IAE_roll + IAE_pitch + IAE_yaw, Eq. (38) [deg s]'
        + (' (mean over the training seeds, summed over the scenarios)'
           if settings.get('train_seeds') else ''),
        **settings, 'bounds_file': space.source, 'design_labels': list(space.labels),
        'lower': [float(v) for v in space.lower], 'upper': [float(v) for v in space.upper],
        'statistics': outputs.statistics(result.best_cost), 'best_run': best_run,
        'convergence': convergence(result.curves),
        'evaluations': int(result.evaluations), 'wall_time_s': round(seconds, 3),
        'cpu_time_s': round(cpu_seconds, 3),
        'load_average': [round(x, 2) for x in os.getloadavg()],
        'evaluations_per_s': float(f'{result.evaluations / max(seconds, 1e-9):.3g}'),
        'runs': run_rows}


def write_variant(out_dir, space, result, summary, params=None):
    """Write the summary JSON, the curves (CSV + PNG) and, if given, the tuned parameter file."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    v = space.variant
    if params is not None:
        stats = summary['statistics']
        chosen = summary.get('chosen', {})
        header = (f'Tuned by GWO ({summary["runs_requested"]} runs x {summary["agents"]} agents x '
                  f'{summary["iterations"]} iterations, seed {summary["seed"]}, protocol '
                  f'{summary.get("protocol", "paper")}) on {summary["scenario"]}: best J = '
                  f'{chosen.get("train_cost", stats["best"]):.4f} deg s '
                  f'({chosen.get("source", "run %d" % summary["best_run"])}).\n'
                  f'Produced by: {summary["command"]}')
        outputs.write_parameter_file(out_dir / f'{v}.yaml', params, header)
    outputs.write_json(out_dir / f'{v}.summary.json', summary)
    outputs.write_curves_csv(out_dir / f'{v}.curves.csv', result.curves, summary['agents'])
    outputs.plot_curves(out_dir / f'{v}.curves.png', {v: result.curves},
                        f'GWO convergence, {v} ({result.curves.shape[0]} runs)')


def default_out_dir():
    """Return results/tuning/<UTC time>/ (a folder per study; never config/tuned by default)."""
    from quad_attitude_control.paths import results_dir
    stamp = time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())
    return results_dir() / 'tuning' / stamp


def _suites(proto, scenario, suite, validation_suite, evaluator, accept):
    """Return (what the evaluator trains on, scenario label, Suite or None, Suite or None)."""
    from .suite import load_suite
    if suite is None and scenario is None:
        suite = proto['suite']
    if suite is not None and scenario is not None:
        raise ValueError('Give a scenario or a suite to train on, not both.')
    if validation_suite is None:
        validation_suite = proto['validation_suite']
    accept = proto['accept'] if accept is None else accept
    val = (load_suite(validation_suite) if isinstance(validation_suite, (str, Path))
           else validation_suite) if accept else None
    if suite is None:
        scenario = 'pulse' if scenario is None else scenario
        return scenario, scenario, None, val
    s = load_suite(suite) if isinstance(suite, (str, Path)) else suite
    if evaluator != 'batch':
        raise ValueError(f'The suite {s.name} needs the batch evaluator (its sines have a '
                         'setpoint per sample); the graph evaluator flies one --scenario.')
    return s, f'suite {s.name} ({s.digest[:12]})', s, val


def _report(sink, text):
    (sink or (lambda t: print(t, file=sys.stderr)))(text)


def _checks(space, params, plant_params, validation_suite):
    """Return (reasons [str], figures dict) of the acceptance of one candidate's params."""
    from . import acceptance, longrun
    v = space.variant
    figures, reasons = {}, []
    if validation_suite is not None:
        val = acceptance.validate(v, params, validation_suite, plant_params,
                                  seed=VALIDATION_SEED0)
        figures['validation'] = {'suite': val['suite']['name'], 'ok': val['ok'],
                                 'members': {k: {'ok': m['ok'], 'iae_deg_s': m.get('iae_deg_s')}
                                             for k, m in val['members'].items()}}
        reasons += [f'validation {r}' for r in val['reasons']]
        if reasons:
            return reasons, figures
    check = longrun.acceptance(v, params, plant_params=plant_params, seed=ACCEPT_SEED)
    figures['long_run'] = {k: check[k] for k in ('cycles', 'last_vs_first',
                                                 'projection_bound_reached', 'cycle_iae_deg_s')}
    if not check['accepted']:
        reasons.append(f'10-minute long run: last cycle {100 * check["last_vs_first"]:+.1f} % '
                       f'vs first (limit {100 * check["max_growth"]:+.0f} %)'
                       + (', a projection bound reached' if check['projection_bound_reached']
                          else ''))
        return reasons, figures
    if v in longrun.ADAPTIVE:
        ad = acceptance.adaptation_check(v, params, check, plant_params, seed=ACCEPT_SEED)
        figures['adaptation_off'] = ad
        if not ad['ok']:
            reasons.append(f'adaptation off (gamma = 0) is better by '
                           f'{ad["mean_diff_deg_s"]:.3f} deg s per cycle (> CI '
                           f'{ad["ci95_half"]:.3f}) on the 10-minute flight')
    return reasons, figures


class StageClock:
    """Wall and process CPU time [s] of each stage of one variant (summary['stage_times_s'])."""

    def __init__(self):
        """Start the clock of the first stage now."""
        self.times = {}
        self._wall, self._cpu = time.monotonic(), time.process_time()

    def mark(self, stage):
        """Add the time since the previous mark to `stage` (the first: since the start)."""
        wall, cpu = time.monotonic(), time.process_time()
        got = self.times.setdefault(stage, {'wall': 0.0, 'cpu': 0.0})
        got['wall'] = round(got['wall'] + wall - self._wall, 3)
        got['cpu'] = round(got['cpu'] + cpu - self._cpu, 3)
        self._wall, self._cpu = wall, cpu


def _choose(space, result, refined, nested, accept, plant_params, validate=None,
            validation_suite=None, sink=None, clock=None):
    """
    Return (params, chosen dict, rejected list): the best candidate that passes the checks.

    The candidates are the refined points, every run's best and the nested points
    (`nested`: (vector, cost, source variant) each). With
    `validate` (a cost on the validation seeds), each is scored there too and they are ranked
    by the mean over the training and validation seeds (`train_cost` of the result): GWO's
    minimum over thousands of candidates on K seeds is biased low on those seeds (the winner's
    curse), a ranking of a few dozen on K + V seeds hardly is.
    With `accept`, the candidates are tried in rank order until one passes the acceptance
    (`_checks`: the validation suite, the 10-minute long run, for an adaptive variant its
    adaptation switched off); every rejected one is reported (`sink` or stderr) and listed with
    its reasons; a candidate equal to one already tried is skipped. `clock` (StageClock): marks
    'validation seeds' after the ranking (the acceptance is the caller's next mark).
    """
    options = []
    if refined is not None:
        for k, (x, j) in enumerate(zip(*refined)):
            options.append([float(j), f'refinement of start {k}', x])
    for r in np.argsort(result.best_cost, kind='stable'):
        options.append([float(result.best_cost[r]), f'run {int(r)}', result.best_x[r]])
    for x, j, src in nested or ():
        options.append([j, f'nested {src} point', x])
    if validate is not None:
        X = np.array([o[2] for o in options])
        jv = np.asarray(validate(X), dtype=float)
        k, v = validate.weights
        for o, j in zip(options, jv):
            o.append(float(j))
            o[0] = (k * o[0] + v * float(j)) / (k + v)
    if clock is not None:
        clock.mark('validation seeds')
    options.sort(key=lambda o: o[0])
    rejected = []
    tried = []
    for o in options:
        j, source, x = o[:3]
        if any(np.array_equal(x, t) for t in tried):
            continue
        tried.append(x)
        params = space.to_params(x)
        figures = {}
        if accept:
            reasons, figures = _checks(space, params, plant_params, validation_suite)
            if reasons:
                rejected.append({'source': source, 'train_cost': j, 'reasons': reasons,
                                 'vector': [float(v) for v in x], **figures})
                more = f' (+{len(reasons) - 2} more)' if len(reasons) > 2 else ''
                _report(sink, f'{space.variant}: rejected {source} (J {j:.4f}): '
                              + '; '.join(reasons[:2]) + more)
                continue
        chosen = {'source': source, 'train_cost': j, 'vector': [float(v) for v in x],
                  **figures}
        if validate is not None:
            chosen['validation_cost'] = o[3]
        return params, chosen, rejected
    return None, None, rejected


def heldout_gap(space, params, scenario, plant_params, train_cost, evaluator_options):
    """Return the chosen set's mean cost over HELDOUT_SEEDS unseen seeds and its gap [%]."""
    from .batch_eval import BatchEvaluator
    seeds = range(HELDOUT_SEED0, HELDOUT_SEED0 + HELDOUT_SEEDS)
    opts = {k: v for k, v in (evaluator_options or {}).items() if k not in ('seeds',)}
    ev = BatchEvaluator(space, scenario, plant_params=plant_params, seeds=seeds, **opts)
    per_seed = []
    x = space.from_params(params)
    for e in ev.all_episodes:
        J, _ = e.costs(ev.packer.variant_id, ev.packer.pack(x[None, :]))
        per_seed.append(float(J[0]))
    n_sc = len(ev.all_episodes) // len(ev.seeds)
    held = np.array(per_seed).reshape(n_sc, len(ev.seeds)).sum(axis=0)
    mean = float(held.mean())
    half = float(1.96 * held.std(ddof=1) / np.sqrt(held.size))
    return {'seeds': [int(seeds[0]), int(seeds[-1])], 'mean': mean, 'ci95_half': half,
            'train_cost': float(train_cost),
            'gap_pct': float(100.0 * (train_cost - mean) / mean)}


def run(variants, agents=30, iterations=100, runs=30, seed=1, evaluator='batch',
        scenario=None, bounds=None, out_dir=None, schedule='quadratic', command='',
        sink=None, evaluator_options=None, protocol='paper', train_seeds=None,
        warm_start=None, refine_iterations=None, accept=None, nested=None, plant_params=None,
        validation_seeds=None, warm_iterations=None, suite=None, validation_suite=None):
    """
    Tune each variant and write its outputs; return the cross-variant summary dict.

    `protocol` ('paper' or 'robust', PROTOCOLS) gives the defaults of `train_seeds` (K: the
    candidates are scored on seeds 1..K; 0 = the stand's own seed, one table), `warm_start`
    (one wolf per run at the nested it2_fopid point, and at those of the smaller variants tuned
    earlier in this call that the variant contains; such a variant runs `warm_iterations`
    GWO iterations, default the protocol's warm_fraction x iterations), `refine_iterations`
    (combined-move pattern search from the three best distinct run bests
    the best runs), `validation_seeds` (V: the final candidates are ranked on seeds 1..K and
    VALIDATION_SEED0..+V) and `accept` (the 10-minute long-run check before a set is written).
    `nested`: it2_fopid parameters (dict or file) for the warm start when it2_fopid is not
    tuned in this call (default: the out folder's it2_fopid.yaml, then config/tuned/).
    `plant_params`: flat plant parameters (e.g. an identified twin) instead of
    config/plant_sim.yaml. `out_dir` None: results/tuning/<UTC time>/.
    `suite` (a name in config/suites, a path or a Suite): train on every member of the suite
    instead of `scenario`; with neither given, the protocol's (robust: `train`, paper: the
    scenario `pulse`). `validation_suite`: the suite of the acceptance (quad_tuning.acceptance;
    default the protocol's: robust `validation`), checked before the long run when `accept`.
    """
    if protocol not in PROTOCOLS:
        raise ValueError(f'Unknown protocol {protocol!r}; use one of {", ".join(PROTOCOLS)}.')
    proto = PROTOCOLS[protocol]
    train_seeds = proto['train_seeds'] if train_seeds is None else int(train_seeds)
    warm_start = proto['warm_start'] if warm_start is None else bool(warm_start)
    warm_iterations = (max(1, int(round(proto['warm_fraction'] * iterations)))
                       if warm_iterations is None else int(warm_iterations))
    refine_iterations = (proto['refine_iterations'] if refine_iterations is None
                         else int(refine_iterations))
    accept = proto['accept'] if accept is None else bool(accept)
    n_val = proto['validation_seeds'] if validation_seeds is None else int(validation_seeds)
    validation_seeds = list(range(VALIDATION_SEED0, VALIDATION_SEED0 + n_val))
    out_dir = Path(default_out_dir() if out_dir is None else out_dir)
    train_on, scenario, suite, validation_suite = _suites(proto, scenario, suite,
                                                          validation_suite, evaluator, accept)
    if isinstance(plant_params, (str, Path)):
        from quad_plant_sim.params import BY_NAME
        source = str(plant_params)
        plant_params = {k: v for k, v in outputs.load_parameter_file(plant_params, 'plant_sim')
                        .items() if k in BY_NAME}
    else:
        source = None
    wide = use_wide_vectors()       # before the first compilation of this process
    seeds = list(range(1, train_seeds + 1)) if train_seeds > 0 else None
    settings = {'command': command, 'code_commit': code_commit(), 'threads': _threads(),
                'vector_bits': 512 if wide else 'host default', 'machine': machine(),
                'protocol': protocol, 'scenario': scenario, 'evaluator': evaluator,
                'agents': agents, 'iterations': iterations, 'runs_requested': runs,
                'seed': seed, 'schedule': schedule,
                'train_seeds': seeds, 'warm_start': warm_start,
                'warm_iterations': warm_iterations if warm_start else None,
                'refine_iterations': refine_iterations, 'long_run_acceptance': accept,
                'validation_seeds': validation_seeds,
                'suite': suite.describe() if suite is not None else None,
                'validation_suite': (validation_suite.describe()
                                     if validation_suite is not None else None),
                'plant_params_file': source}
    options = dict(evaluator_options or {})
    if seeds is not None:
        options['seeds'] = seeds
    if plant_params is not None:
        options['plant_params'] = plant_params
    it2 = _nested_source(nested, out_dir) if warm_start else None
    pid = _study_file('pid', out_dir) if warm_start else None
    if warm_start and 'pid' in variants and 'it2_fopid' in variants:
        # the baseline first: its PID-equivalent point starts it2_fopid's search
        variants = ['pid'] + [v for v in variants if v != 'pid']
    nested_from = {}        # the larger variants tuned in this study, for the ones above them
    summaries = {}
    for v in variants:
        steal0 = _steal_ticks()
        started = time.monotonic()
        clock = StageClock()
        space = load_space(v, bounds if (bounds and len(variants) == 1) else None)
        cost = make_evaluator(evaluator, space, train_on, **options)
        nested_pt = None
        initial = None
        its = iterations
        points = []         # (vector, cost, source variant, where from, exact) per nested point
        nested_src = None
        if warm_start and v == 'it2_fopid' and pid is not None:
            # not nested (a fuzzy set only approximates a PID): one wolf starts at the PID's
            # equivalent point, the GWO keeps its full iterations (design.pid_equivalent)
            x0 = space.clip(space.from_params(pid_equivalent(pid[0])))
            points.append((x0, float(np.asarray(cost(x0[None, :])).ravel()[0]), 'pid',
                           pid[1], False))
            nested_pt, initial, nested_src = (x0, points[0][1]), x0[None, :], pid[1]
            exact = False
        if warm_start and v not in ('it2_fopid', 'pid') and it2 is not None:
            nested_src = it2[1]
            for src in CONTAINS[v]:
                got = it2 if src == 'it2_fopid' else nested_from.get(src)
                if got is None:
                    continue
                x0, ok = nested_start(space, got[0], src)
                points.append((x0, float(np.asarray(cost(x0[None, :])).ravel()[0]), src,
                               got[1], ok))
            x0, j0, _, _, exact = points[0]
            nested_pt = (x0, j0)
            initial = np.array([pt[0] for pt in points])
            its = warm_iterations
        progress = Progress(v, its, sink=sink)
        clock.mark('setup and start points')
        result, seconds, cpu = tune_variant(space, cost, agents, its, runs, seed,
                                            schedule, progress, initial)
        clock.mark('gwo')
        summary = variant_summary(space, result, seconds, dict(settings, iterations=its), cpu)
        if nested_pt is not None:
            summary['nested'] = {'source': nested_src, 'cost': nested_pt[1], 'exact': exact,
                                 'gwo_gain': float(nested_pt[1] - result.best_cost.min())}
            summary['nested_points'] = [
                {'variant': src, 'source': where, 'cost': j, 'exact': ok}
                for _, j, src, where, ok in points]
        refined = None
        if refine_iterations > 0:
            top = distinct_best(result.best_x, result.best_cost, 3)
            t0 = time.monotonic()
            told = Progress(f'{v} refinement', refine_iterations, sink=sink)
            best_so_far = []

            def refine_progress(t, j, evaluations, told=told, best_so_far=best_so_far):
                best_so_far.append(float(np.min(j)))
                told(t, j, evaluations)
            probes = {}
            rx, rj, done = refine(cost, space, result.best_x[top], result.best_cost[top],
                                  refine_iterations, progress=refine_progress, stats=probes)
            refined = (rx, rj)
            if sink is None and done < refine_iterations:
                print(file=sys.stderr)          # end the progress line of a converged search
            summary['refinement'] = {
                'starts': [f'run {int(r)}' for r in top], 'iterations': done,
                'max_iterations': refine_iterations, 'converged': done < refine_iterations,
                'costs_before': [float(c) for c in result.best_cost[top]],
                'costs_after': [float(c) for c in rj],
                'gain': float(result.best_cost.min() - rj.min()),
                'last_quarter_change': float(
                    best_so_far[max(0, int(round(0.75 * done)) - 1)] - best_so_far[-1])
                if best_so_far else 0.0,
                'wall_time_s': round(time.monotonic() - t0, 3),
                'probes_flown': probes['flown'], 'probes_reused': probes['reused']}
            clock.mark('refinement')
        validate = None
        if validation_seeds and evaluator == 'batch':
            validate = make_evaluator(evaluator, space, train_on,
                                      **dict(options, seeds=validation_seeds))
            validate.weights = (max(1, train_seeds), len(validation_seeds))
        params, chosen, rejected = _choose(space, result, refined,
                                           [(x, j, src) for x, j, src, _, _ in points],
                                           accept, plant_params, validate, validation_suite,
                                           sink, clock)
        clock.mark('acceptance')
        summary['chosen'] = chosen
        summary['rejected'] = rejected
        if params is not None and evaluator == 'batch':
            summary['heldout'] = heldout_gap(space, params, train_on, plant_params,
                                             chosen['train_cost'], evaluator_options)
        elif rejected and evaluator == 'batch':
            # nothing written: the held-out figures of the best-ranked (rejected) candidate
            top = rejected[0]
            summary['heldout_best_rejected'] = dict(heldout_gap(
                space, space.to_params(np.array(top['vector'])), train_on, plant_params,
                top['train_cost'], evaluator_options), source=top['source'])
        clock.mark('held-out seeds')
        steal1 = _steal_ticks()
        summary['steal_pct'] = round(100.0 * (steal1[0] - steal0[0])
                                     / max(1, steal1[1] - steal0[1]), 2)
        # Everything of this variant: GWO, refinement, validation, the long run, held-out seeds.
        summary['total_wall_time_s'] = round(time.monotonic() - started, 3)
        summary['stage_times_s'] = clock.times
        write_variant(out_dir, space, result, summary, params)
        if params is None:
            msg = (f'{v}: no tuned set passed the acceptance ({len(rejected)} candidates '
                   f'rejected); {out_dir / (v + ".yaml")} not written (see {v}.summary.json)')
            (sink or (lambda text: print(text, file=sys.stderr)))(msg)
        summaries[v] = summary
        where = f'{v} of this study'
        if params is None and rejected:
            # a warm start needs a point to search from, not an accepted set: the best-ranked
            # candidate (the larger variant passes its own acceptance)
            params = space.to_params(np.array(rejected[0]['vector']))
            where = f'{v} of this study (best-ranked, rejected)'
        if v == 'it2_fopid' and params is not None:
            it2 = (params, where)
        elif v == 'pid' and params is not None:
            pid = (params, where)
        elif params is not None:
            nested_from[v] = (params, where)
    if len(variants) > 1:
        total = merge(out_dir, variants, command)
    else:
        total = summary_of(summaries)
    total['out_dir'] = str(out_dir)
    return total


def _study_file(variant, out_dir):
    """Return (params, source) of `variant`: this study's file, else config/tuned's, or None."""
    from quad_attitude_control.paths import config_dir
    for path in (Path(out_dir) / f'{variant}.yaml', config_dir() / 'tuned' / f'{variant}.yaml'):
        if path.exists():
            return outputs.load_parameter_file(path), str(path)
    return None


def _nested_source(nested, out_dir):
    """Return (it2_fopid params, source) for the warm start, or None when there is none."""
    if isinstance(nested, dict):
        return nested, 'given parameters'
    if not nested:
        return _study_file('it2_fopid', out_dir)
    if not Path(nested).exists():
        raise ValueError(f'The nested it2_fopid file {nested} does not exist.')
    return outputs.load_parameter_file(Path(nested)), str(Path(nested))


def summary_of(summaries, costs=None, command=''):
    """Return the cross-variant summary: statistics per variant and Wilcoxon p-values."""
    if costs is None:
        costs = {v: np.array([r['best_cost'] for r in s['runs']]) for v, s in summaries.items()}
    first = next(iter(summaries.values()))
    keys = ('protocol', 'train_seeds', 'validation_seeds', 'warm_start', 'warm_iterations',
            'refine_iterations', 'suite', 'validation_suite',
            'long_run_acceptance', 'machine', 'plant_params_file')
    return {'command': command or first['command'],
            'variant_commands': {v: s['command'] for v, s in summaries.items()},
            'scenario': first['scenario'], 'agents': first['agents'],
            'iterations': first['iterations'], 'runs': first['runs_requested'],
            'seed': first['seed'], 'code_commit': first.get('code_commit'),
            **{k: first.get(k) for k in keys},
            'variants': {v: {**s['statistics'], 'wall_time_s': s['wall_time_s'],
                             'total_wall_time_s': s.get('total_wall_time_s'),
                             'cpu_time_s': s.get('cpu_time_s'),
                             'evaluations_per_s': s['evaluations_per_s'],
                             'threads': s.get('threads'),
                             'steal_pct': s.get('steal_pct'),
                             'stage_times_s': s.get('stage_times_s'),
                             'chosen': {k: (s.get('chosen') or {}).get(k)
                                        for k in ('source', 'train_cost')},
                             'nested': s.get('nested'),
                             'refinement_gain': (s.get('refinement') or {}).get('gain'),
                             'heldout': s.get('heldout'),
                             'rejected': [{'source': r['source'], 'reasons': r.get('reasons')}
                                          for r in s.get('rejected') or ()],
                             'convergence': {k: s.get('convergence', {}).get(k)
                                             for k in ('median', 'max',
                                                       'runs_improving_over_0_5')},
                             'written': s.get('chosen') is not None}
                         for v, s in summaries.items()},
            'wilcoxon_ranksum_p': outputs.wilcoxon_table(costs) if len(costs) > 1 else {},
            'total_wall_time_s': round(sum(s.get('total_wall_time_s', s['wall_time_s'])
                                           for s in summaries.values()), 3)}


def merge(out_dir, variants, command='', note=''):
    """Write summary.json and convergence.png across the variants' outputs in out_dir."""
    import csv
    out_dir = Path(out_dir)
    summaries, curves = {}, {}
    for v in variants:
        path = out_dir / f'{v}.summary.json'
        if not path.exists():
            raise ValueError(f'{path} is missing; tune {v} first.')
        summaries[v] = json.loads(path.read_text())
        with open(out_dir / f'{v}.curves.csv') as f:
            rows = list(csv.reader(f))
        runs = [i for i, h in enumerate(rows[0]) if h.startswith('run_')]
        curves[v] = np.array([[float(r[i]) for r in rows[1:]] for i in runs])
    total = summary_of(summaries, command=command)
    if note:
        total['note'] = note
    outputs.write_json(out_dir / 'summary.json', total)
    outputs.plot_curves(out_dir / 'convergence.png', curves,
                        f'GWO convergence on {total["scenario"]}: median and IQR over '
                        f'{total["runs"]} runs')
    return total


def build_parser():
    """Return the command-line parser of the tuner."""
    p = argparse.ArgumentParser(prog='python -m quad_tuning.tune', description=__doc__.split(
        '\n\n')[0].strip())
    p.add_argument('--variant', default='all', help="a variant, comma list, 'fuzzy' or 'all'")
    p.add_argument('--protocol', choices=tuple(PROTOCOLS), default='robust',
                   help='robust (default): K training seeds, nested warm start, refinement, '
                        'long-run acceptance; paper: 30 x 30 x 100 on pulse, one noise table')
    p.add_argument('--agents', type=int, default=None, help='default: the protocol (30)')
    p.add_argument('--iterations', type=int, default=None, help='default: the protocol (100)')
    p.add_argument('--runs', type=int, default=None, help='default: the protocol (30)')
    p.add_argument('--train-seeds', type=int, default=None, metavar='K',
                   help='score each candidate on noise seeds 1..K (0: the stand seed; '
                        'default: the protocol, robust 2)')
    p.add_argument('--warm-iterations', type=int, default=None,
                   help='GWO iterations of a warm-started variant (default: the protocol, '
                        'robust: half of --iterations)')
    p.add_argument('--refine-iterations', type=int, default=None,
                   help='pattern-search iterations after GWO (default: the protocol)')
    p.add_argument('--validation-seeds', type=int, default=None, metavar='V',
                   help='rank the final candidates on V more seeds from %d (default: the '
                        'protocol, robust 8)' % VALIDATION_SEED0)
    p.add_argument('--no-acceptance', action='store_true',
                   help='write the best set even if it fails the acceptance (validation '
                        'suite, 10-minute long run, adaptation off)')
    p.add_argument('--nested', default=None,
                   help='it2_fopid parameter file for the warm start of the larger variants')
    p.add_argument('--seed', type=int, default=1)
    p.add_argument('--evaluator', choices=('batch', 'graph'), default='batch')
    p.add_argument('--scenario', default=None,
                   help='train on this scenario instead of a suite: a name in config/scenarios '
                        'or a path; a comma list sums their costs (default: the protocol\'s, '
                        'paper: pulse)')
    p.add_argument('--suite', default=None,
                   help='train on every member of this suite (config/suites; default: the '
                        'protocol\'s, robust: train)')
    p.add_argument('--validation-suite', default=None,
                   help='the acceptance\'s suite (config/suites; default: the protocol\'s, '
                        'robust: validation)')
    p.add_argument('--plant-params', default=None, metavar='FILE',
                   help='plant_sim parameter file of the stand to tune on (default '
                        'config/plant_sim.yaml), e.g. an identified twin')
    p.add_argument('--bounds', default=None, help='bounds YAML (one variant only)')
    p.add_argument('--schedule', choices=gwo.SCHEDULES, default='quadratic',
                   help='k schedule: quadratic = Eq. (37), linear = original GWO')
    p.add_argument('--out', default=None,
                   help='output folder (default results/tuning/<UTC time>/; pass config/tuned '
                        'to replace the committed gains)')
    p.add_argument('--merge', action='store_true',
                   help='only write summary.json (Wilcoxon) from the variants already in --out')
    p.add_argument('--note', default='', help='a note stored in summary.json (with --merge)')
    return p


def check_inputs(args):
    """Check the plant file's content, the scenario and the bounds file before any flight."""
    from quad_plant_sim import inputs
    from quad_scenarios.scenario import load_scenario
    if args.plant_params:
        inputs.plant_file(args.plant_params)
    if args.bounds:
        inputs.existing_file(args.bounds, '--bounds')
    for name in (args.scenario or '').split(','):
        if name.strip():
            load_scenario(name.strip())   # ScenarioError (a ValueError): one sentence


def main(argv=None):
    """Parse the command line, run the study, print where the outputs went."""
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser().parse_args(argv)
    try:
        variants = parse_variants(args.variant)
        if args.bounds and len(variants) > 1:
            raise ValueError('--bounds applies to one variant; pass --variant with one name.')
        proto = PROTOCOLS[args.protocol]
        sizes = {n: proto[n] if getattr(args, n) is None else getattr(args, n)
                 for n in ('agents', 'iterations', 'runs')}
        for name, value in sizes.items():
            if value < (3 if name == 'agents' else 1):
                raise ValueError(f'--{name} is too small.')
        if args.warm_iterations is not None and args.warm_iterations < 1:
            raise ValueError('--warm-iterations is too small.')
        for name in ('train_seeds', 'validation_seeds', 'refine_iterations'):
            if getattr(args, name) is not None and getattr(args, name) < 0:
                raise ValueError(f'--{name.replace("_", "-")} must be 0 or more.')
        if args.plant_params and args.evaluator != 'batch':
            raise ValueError('--plant-params is for the batch evaluator; the graph evaluator '
                             'flies the running plant_sim (start it with --params-file).')
        if args.plant_params and not Path(args.plant_params).is_file():
            raise ValueError(f'--plant-params: {args.plant_params} not found.')
        check_inputs(args)
        command = 'python -m quad_tuning.tune ' + ' '.join(shlex.quote(a) for a in argv)
        if args.merge:
            if not args.out:
                raise ValueError('--merge needs --out (the folder holding the variants).')
            total = merge(args.out, variants, command, args.note)
            print(json.dumps(total['wilcoxon_ranksum_p'], indent=1))
            return 0
        total = run(variants, sizes['agents'], sizes['iterations'], sizes['runs'], args.seed,
                    args.evaluator, args.scenario, args.bounds, args.out, args.schedule,
                    command, protocol=args.protocol, train_seeds=args.train_seeds,
                    refine_iterations=args.refine_iterations,
                    warm_iterations=args.warm_iterations,
                    validation_seeds=args.validation_seeds,
                    accept=False if args.no_acceptance else None, nested=args.nested,
                    plant_params=args.plant_params, suite=args.suite,
                    validation_suite=args.validation_suite)
    except ValueError as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    for v, s in total['variants'].items():
        held = s.get('heldout') or {}
        extra = (f'  held-out {held["mean"]:.4f} +- {held["ci95_half"]:.3f} (gap '
                 f'{held["gap_pct"]:+.2f} %)' if held else '')
        state = '' if s.get('written', True) else '  NOT WRITTEN (acceptance)'
        print(f'{v:<24} best {s["best"]:.4f}  median {s["median"]:.4f}  worst {s["worst"]:.4f}'
              f'  ({s["wall_time_s"]:.1f} s, {format_rate(s["evaluations_per_s"])} eval/s){extra}'
              f'{state}')
        for r in s.get('rejected') or ():
            why = '; '.join(r.get('reasons') or ())
            print(f'    rejected {r["source"]}: {why}')
    if total.get('suite'):
        su = total['suite']
        print(f'trained on suite {su["name"]} (sha256 {su["sha256"][:12]}, '
              f'{len(su["members"])} members)')
    print(f'total {total["total_wall_time_s"] / 60:.2f} min')
    print(f'outputs in {total["out_dir"]}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
