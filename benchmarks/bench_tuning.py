"""
Benchmarks of the tuning: GWO overhead (vs mealpy), batch and naive episodes, the protocol.

Figures:
- gwo_overhead_us_per_iteration: one GWO iteration for 30 agents x 14 dims, the cost excluded.
- gwo_vs_mealpy_overhead_ratio: mealpy 3.0.3 OriginalGWO's overhead per iteration over ours,
  measured in the same run (mealpy pins numpy <= 1.26, so it runs in its own venv
  .venv-mealpy, created here when missing, in a subprocess).
- episodes_per_s_batch: 30 s pulse episodes per second, batch of 900, adaptive_it2_nl_fopid.
- episodes_per_s_naive: the same, one candidate at a time through the Python classes.
- paper_protocol_minutes: 4 fuzzy variants x 30 runs x 30 agents x 100 iterations on pulse,
  measured end to end (GWO + batch evaluator); --quick extrapolates from fewer iterations.
The batch figures use the vector width the tuner uses (quad_tuning.vector_width: 512 bits on an
AVX-512 host); each says which in its note.
"""
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from benchlib import emit, figure, parse_args, StealMeter

ROOT = Path(__file__).resolve().parents[1]
for _pkg in ('quad_tuning', 'quad_scenarios', 'quad_logging'):
    sys.path.insert(0, str(ROOT / 'src' / _pkg))
MEALPY_VENV = ROOT / '.venv-mealpy'
AGENTS, DIMS = 30, 14

MEALPY_TIMER = r'''
import json, sys, time
import numpy as np
from mealpy import FloatVar, GWO
agents, dims, epochs = int(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3])
spent = [0.0]
def cost(x):
    t0 = time.perf_counter()
    j = float(np.sum((x - 0.3) ** 2))
    spent[0] += time.perf_counter() - t0
    return j
problem = {'obj_func': cost, 'bounds': FloatVar(lb=[-1.0] * dims, ub=[1.0] * dims),
           'minmax': 'min', 'log_to': None}
times = []
for rep in range(5):
    spent[0] = 0.0
    model = GWO.OriginalGWO(epoch=epochs, pop_size=agents)
    t0 = time.perf_counter()
    model.solve(problem, seed=rep)
    times.append((time.perf_counter() - t0 - spent[0]) / epochs)
times.sort()
print(json.dumps({'us_per_iteration': times[len(times) // 2] * 1e6, 'runs': len(times)}))
'''


def ensure_mealpy():
    """Return the venv python with mealpy 3.0.3 (creating .venv-mealpy), or (None, reason)."""
    python = MEALPY_VENV / 'bin' / 'python'
    probe = [str(python), '-c', 'import mealpy; assert mealpy.__version__ == "3.0.3"']
    if python.exists() and subprocess.run(probe, capture_output=True).returncode == 0:
        return python, None
    try:
        subprocess.run([sys.executable, '-m', 'venv', '--clear', str(MEALPY_VENV)],
                       check=True, capture_output=True, timeout=300)
        subprocess.run([str(python), '-m', 'pip', 'install', '-q', 'mealpy==3.0.3'],
                       check=True, capture_output=True, timeout=900)
    except (subprocess.SubprocessError, OSError) as exc:
        return None, f'mealpy 3.0.3 could not be installed into {MEALPY_VENV}: {exc}'
    if subprocess.run(probe, capture_output=True).returncode != 0:
        return None, 'mealpy 3.0.3 was installed but does not import'
    return python, None


def gwo_overhead_us(iterations, repeats):
    """Return the median time [us] of one GWO iteration (tell + move) without the cost."""
    from quad_tuning.gwo import GreyWolfPacks
    lower, upper = -np.ones(DIMS), np.ones(DIMS)
    costs = np.random.default_rng(0).random((iterations, AGENTS))
    times = []
    for rep in range(repeats):
        packs = GreyWolfPacks(lower, upper, AGENTS, iterations, runs=1, seed=rep)
        start = time.perf_counter()
        for t in range(iterations):
            packs.positions()
            packs.tell(costs[t])
            packs.move(t)
        times.append((time.perf_counter() - start) / iterations)
    return float(np.median(times)) * 1e6


def mealpy_overhead_us(iterations):
    """Return (mealpy's overhead per iteration [us], runs) or (None, reason)."""
    python, reason = ensure_mealpy()
    if python is None:
        return None, reason
    proc = subprocess.run([str(python), '-c', MEALPY_TIMER, str(AGENTS), str(DIMS),
                           str(iterations)], capture_output=True, text=True, timeout=900)
    if proc.returncode != 0:
        return None, f'the mealpy timing failed: {proc.stderr.strip().splitlines()[-1:]}'
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    return out['us_per_iteration'], out['runs']


def gwo_figures(quick):
    """Measure our GWO overhead and mealpy's in the same run."""
    iterations, repeats = (200, 5) if quick else (1000, 9)
    ours = gwo_overhead_us(iterations, repeats)
    figs = {'gwo_overhead_us_per_iteration': figure(
        ours, 'us', '< mealpy', repeats)}
    theirs, runs = mealpy_overhead_us(100 if quick else 300)
    if theirs is None:
        fig = figure(None, 'ratio', '> 1', 0)
        fig['note'] = runs
    else:
        fig = figure(theirs / ours, 'ratio', '> 1', runs)
        fig['note'] = f'mealpy OriginalGWO {theirs:.1f} us/iteration vs ours {ours:.1f}'
    figs['gwo_vs_mealpy_overhead_ratio'] = fig
    return figs


def bench_candidates(space, n):
    """Return n design vectors that fly whole episodes: the tuned one (or the box middle) +-1 %."""
    from quad_tuning import outputs
    tuned = ROOT / 'config' / 'tuned' / f'{space.variant}.yaml'
    if tuned.exists():
        x0 = space.clip(space.from_params(outputs.load_parameter_file(tuned)))
    else:
        x0 = 0.5 * (space.lower + space.upper)
    rng = np.random.default_rng(0)
    return space.clip(x0 * (1.0 + 0.01 * (rng.random((n, space.dim)) - 0.5)))


def episode_figures(quick):
    """Measure batch episodes/s (batch 900, exact costs) and naive episodes/s (one at a time)."""
    from quad_tuning import batch_eval, design
    space = design.load_space('adaptive_it2_nl_fopid')
    ev = batch_eval.BatchEvaluator(space, 'pulse')
    X = bench_candidates(space, 900)
    ev(X[:2])                                             # compile / load the numba cache
    repeats = 1 if quick else 3
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        ev(X)
        times.append(time.perf_counter() - start)
    full = int(np.sum(ev.last_status == batch_eval.ST_DONE))
    batch = figure(900 / float(np.median(times)), 'episodes/s', '>= 1200 (5 min protocol)',
                   repeats)
    batch['note'] = f'{full} of 900 candidates flew the whole 30 s episode; exact costs'
    n_naive = 2 if quick else 5
    start = time.perf_counter()
    for x in X[:n_naive]:
        batch_eval.reference_episode(space.variant, space.to_params(x), 'pulse')
    naive = figure(n_naive / (time.perf_counter() - start), 'episodes/s', '(reference)',
                   n_naive)
    naive['note'] = 'AttitudeLaw + Stand stepped from Python, one candidate at a time'
    return {'episodes_per_s_batch': batch, 'episodes_per_s_naive': naive}


def _machine_state(fig, meter):
    """Add the hypervisor steal over the run and the load average at its end to a figure."""
    import os
    fig['steal_pct'] = meter.rounded()
    fig['load_1min'] = round(os.getloadavg()[0], 2)
    return fig


def protocol_figure(quick):
    """Time the paper's protocol for the four fuzzy variants (--quick: 10 iterations, x10)."""
    import tempfile
    from quad_tuning import tune
    iterations = 10 if quick else 100
    with tempfile.TemporaryDirectory() as out, StealMeter() as meter:
        start = time.perf_counter()
        tune.run(list(tune.FUZZY_VARIANTS), 30, iterations, 30, 1, out_dir=out,
                 command='bench_tuning', sink=lambda text: None)
        seconds = time.perf_counter() - start
    fig = _machine_state(figure(seconds / 60.0 * 100 / iterations, 'min', '<= 5', iterations),
                         meter)
    fig['note'] = ('4 fuzzy variants x 30 runs x 30 agents x 100 iterations on pulse'
                   + (f'; extrapolated from {iterations} iterations (the first ones, '
                      'the slowest)' if quick else '; measured end to end'))
    return {'paper_protocol_minutes': fig}


def stage_totals(total):
    """Return {stage: (wall, CPU) [s]} summed over the variants of a tune.run summary."""
    out = {}
    for s in total['variants'].values():
        for stage, t in (s.get('stage_times_s') or {}).items():
            w, c = out.get(stage, (0.0, 0.0))
            out[stage] = (w + t['wall'], c + t['cpu'])
    return {k: (round(w, 1), round(c, 1)) for k, (w, c) in out.items()}


def robust_protocol_figure(quick):
    """Time the default (robust) protocol, 4 fuzzy variants + PID (--quick: 1/10 budget)."""
    import tempfile
    from quad_tuning import tune
    proto = tune.PROTOCOLS['robust']
    scale = 10 if quick else 1
    iterations = proto['iterations'] // scale
    refine_iterations = max(1, proto['refine_iterations'] // scale)
    with tempfile.TemporaryDirectory() as out, StealMeter() as meter:
        start = time.perf_counter()
        total = tune.run(list(tune.VARIANTS), proto['agents'], iterations, proto['runs'],
                         1, out_dir=out, command='bench_tuning', sink=lambda text: None,
                         protocol='robust', refine_iterations=refine_iterations)
        seconds = time.perf_counter() - start
    fig = _machine_state(figure(seconds / 60.0 * scale, 'min', '<= 10', iterations), meter)
    fig['stages_s'] = stage_totals(total)
    gaps = {v: (s.get('heldout') or {}).get('gap_pct') for v, s in total['variants'].items()}
    written = [v for v, s in total['variants'].items() if s.get('written')]
    su = total['suite']
    fig['note'] = (f'4 fuzzy variants + pid x {proto["runs"]} runs x {proto["agents"]} agents x '
                   f'{proto["iterations"]} iterations on suite {su["name"]} '
                   f'({len(su["members"])} members, sha256 {su["sha256"][:12]}), '
                   f'K = {proto["train_seeds"]} training seeds, nested warm start, '
                   f'{proto["refine_iterations"]} refinement iterations, acceptance on suite '
                   f'{total["validation_suite"]["name"]} and 10-minute flights'
                   + (f'; extrapolated from 1/{scale} of the budget' if quick
                      else '; measured end to end')
                   + '; per variant [s] ' + ', '.join(
                       f'{v} {s["total_wall_time_s"]:.0f}' for v, s in total['variants'].items())
                   + f'; accepted {len(written)}/{len(total["variants"])} '
                   + f'({", ".join(written) or "none"})'
                   + '; held-out gap [%] ' + ', '.join(f'{v} {g:+.2f}' for v, g in gaps.items()
                                                       if g is not None)
                   + '; stages, all variants [s wall / CPU] ' + ', '.join(
                       f'{k} {w:.0f}/{c:.0f}' for k, (w, c) in fig['stages_s'].items()))
    return {'robust_protocol_minutes': fig}


def main():
    """Run the tuning benchmarks and write the figures."""
    args = parse_args(__doc__.strip().splitlines()[0])
    for pkg in ('quad_attitude_control', 'quad_plant_sim'):
        sys.path.insert(1, str(ROOT / 'src' / pkg))
    from quad_tuning.vector_width import use_wide_vectors
    vectors = '512-bit vectors' if use_wide_vectors() else "numba's default vector width"
    figures = {}
    figures.update(gwo_figures(args.quick))
    figures.update(episode_figures(args.quick))
    figures.update(protocol_figure(args.quick))
    figures.update(robust_protocol_figure(args.quick))
    for name in ('episodes_per_s_batch', 'paper_protocol_minutes', 'robust_protocol_minutes'):
        figures[name]['note'] += f'; {vectors}'
    emit(figures, args.out)
    return 0


if __name__ == '__main__':
    sys.exit(main())
