"""Small helpers shared by the bench scripts: timing and the JSON figure contract."""
import argparse
import json
import statistics
import time
from pathlib import Path


def parse_args(description):
    """Parse the common bench arguments: --out FILE and --quick."""
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument('--out', type=Path, help='write the figures as JSON here')
    parser.add_argument('--quick', action='store_true', help='fewer repetitions')
    return parser.parse_args()


def median_time_s(fn, repeats, warmup=1):
    """Return the median wall time [s] of `fn()` over `repeats` calls after `warmup` calls."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def figure(value, unit, target, runs):
    """Return one figure in the bench.json format ("machine" is added by run_all.py)."""
    return {'value': None if value is None else float(value), 'unit': unit,
            'target': target, 'runs': int(runs)}


def emit(figures, out):
    """Print the figures and write them to `out` (if given)."""
    for name, fig in figures.items():
        value = 'n/a' if fig['value'] is None else f"{fig['value']:.4g}"
        print(f"{name:<40}{value:>14} {fig['unit']:<12} target {fig['target']}")
    if out:
        Path(out).write_text(json.dumps(figures, indent=2) + '\n')
