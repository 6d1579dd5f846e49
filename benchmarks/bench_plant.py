"""
Benchmark of the stand model: plant_candidate_steps_per_s (batch 900, 20 RK4 sub-steps each).

`python benchmarks/bench_plant.py --out F.json` prints the figure and writes
{figure: {value, unit, target, runs}}. The graph figures (lockstep_real_time_factor,
graph_latency_p99_ms, loop_jitter_p99_ms) are printed by test/test_plant_graph.py for now.
"""
import argparse
import json
import time

import numpy as np
from quad_plant_sim import model


def plant_steps_per_s(n=900, steps=500, block=150, runs=3):
    """Return the best of `runs` candidate control steps per second over 2 numba threads."""
    pp = model.pack_plant({}, n)
    esc = np.full((n, 4), float(model.hover_esc_us(pp)[0])) + np.linspace(0, 40, n)[:, None]
    dist = np.zeros((n, 3))
    x = model.initial_state(pp, np.zeros((n, 3)))
    model.plant_advance_parallel(pp, x, esc, dist, 20, 1e-3, block)
    best = 0.0
    for _ in range(runs):
        x = model.initial_state(pp, np.zeros((n, 3)))
        t0 = time.perf_counter()
        for _ in range(steps):
            model.plant_advance_parallel(pp, x, esc, dist, 20, 1e-3, block)
        best = max(best, n * steps / (time.perf_counter() - t0))
    return best, runs


def main():
    """Run the benchmark, print and write the figures."""
    parser = argparse.ArgumentParser(description=__doc__.split('\n')[1])
    parser.add_argument('--out', default=None)
    args = parser.parse_args()
    value, runs = plant_steps_per_s()
    figures = {'plant_candidate_steps_per_s': {
        'value': value, 'unit': 'candidate-steps/s', 'target': '>= 5e6', 'runs': runs}}
    for k, v in figures.items():
        print(f"{k}: {v['value']:.3g} {v['unit']} (target {v['target']}, best of {v['runs']})")
    if args.out:
        with open(args.out, 'w') as f:
            json.dump(figures, f, indent=2)


if __name__ == '__main__':
    main()
