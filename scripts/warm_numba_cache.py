"""
Compile the project's shared numba kernels once, into numba's on-disk cache (bootstrap step 5).

The control law (every node, the batch evaluator), the plant (plant_sim, the virtual Arduino)
and the batch evaluator's episode loop are compiled on their first use in a clone and loaded
from numba's cache (`__pycache__` beside the sources) after that. Compiling takes minutes on two
cores; done here, once, before `make demo` or `make test` start several processes at a time,
those processes load the kernels instead of each compiling the same ones at once. Run with the
project's environment (scripts/env.sh); `--quiet` prints nothing when everything was cached.
"""
import sys
import time

import numpy as np


def law():
    """The controller node's kernel, as `_compile_law` runs it (every variant shares it)."""
    from quad_attitude_control.law import AttitudeLaw
    law = AttitudeLaw('pid')
    law.step(np.zeros(3), np.zeros(3), np.zeros(3))
    law.reset()


def plant():
    """plant_sim's kernels in both modes, as `_compile_stand` runs them."""
    from quad_plant_sim.stand import Stand
    stand = Stand()
    esc = np.full(4, 1000.0)
    stand.step(esc)
    stand.advance(esc, n_substeps=1)
    stand.measure()
    stand.reset()


def batch():
    """The batch evaluator's episode loop (tuning, demo, experiments), one short call."""
    from quad_tuning import batch_eval, design
    space = design.load_space('it2_fopid')
    X = np.array([space.lower + 0.5 * (space.upper - space.lower)])
    batch_eval.BatchEvaluator(space, 'pulse')(X)


def main(argv):
    quiet = '--quiet' in argv
    took = {}
    for step in (law, plant, batch):
        start = time.monotonic()
        step()
        took[step.__name__] = time.monotonic() - start
    if not quiet or sum(took.values()) > 5.0:
        print('[bootstrap] numba kernels ready: ' + ', '.join(
            f'{name} {s:.0f} s' for name, s in took.items()) + ' (compiled or loaded)')
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
