"""The tuner's 512-bit vectors: switched on before numba compiles, and the same costs as 256."""
import json
import os
import subprocess
import sys

import llvmlite.binding as llvm
import numpy as np
import pytest

AVX512 = bool(llvm.get_host_cpu_features().get('avx512f', False))

# One fresh interpreter per width: numba fixes its target at the first compilation.
PROBE = r'''
import json, sys
from quad_tuning.vector_width import use_wide_vectors
wide = use_wide_vectors()          # first: importing the kernels fixes numba's target
import numpy as np
from numba import njit
from quad_tuning import batch_eval, design

@njit
def axpy(a, b):
    for i in range(a.shape[0]):
        a[i] = 2.0 * a[i] + b[i]

x = np.ones(256)
axpy(x, x)
asm = '\n'.join(axpy.inspect_asm().values())
from quad_attitude_control.paths import config_dir
from quad_tuning.tune import nested_start
space = design.load_space('adaptive_it2_nl_fopid')
tuned = config_dir() / 'tuned'
summary = json.loads((tuned / f'{space.variant}.summary.json').read_text())
# Tuned controllers: the run bests and the chosen (refined) set of adaptive_it2_nl_fopid,
# and it2_fopid's cold-started run bests at their nested points in this space (the warm-
# started runs may all end at one point).
X = [run['best_vector'] for run in summary['runs']] + [summary['chosen']['vector']]
it2 = design.load_space('it2_fopid')
for run in json.loads((tuned / 'it2_fopid.summary.json').read_text())['runs']:
    X.append(nested_start(space, it2.to_params(np.array(run['best_vector'])))[0])
# and 25 random candidates inside the bounds (a study of a few runs gives few distinct points)
rng = np.random.default_rng(7)
X += list(space.lower + rng.random((25, space.lower.size)) * (space.upper - space.lower))
X = np.array(X)
J = batch_eval.BatchEvaluator(space, 'pulse', noise=True)(X)
print(json.dumps({'wide': wide, 'zmm': 'zmm' in asm, 'again': use_wide_vectors(),
                  'J': [float(j).hex() for j in J], 'distinct': len({tuple(x) for x in X})}))
'''


def _probe(**env):
    run_env = {k: v for k, v in os.environ.items()
               if k not in ('NUMBA_CPU_NAME', 'NUMBA_CPU_FEATURES', 'QUAD_TUNING_VECTOR_BITS')}
    out = subprocess.run([sys.executable, '-c', PROBE], env={**run_env, **env},
                         capture_output=True, text=True, timeout=900, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.skipif(not AVX512, reason='the host has no AVX-512: there is no wider vector')
def test_wide_vectors_compile_512_bit_code_with_the_same_costs():
    wide, default = _probe(), _probe(QUAD_TUNING_VECTOR_BITS='256')
    assert wide['wide'] and wide['zmm'] and wide['again']
    assert not default['wide']
    # Intel cores: LLVM's prefer-256-bit tuning keeps the default at 256 bits, so the switch is
    # what brings zmm code. AMD Zen 4 (znver4) has no such preference: its default is already
    # 512-bit and the switch changes nothing there (seen on the project's EPYC machines).
    if not llvm.get_host_cpu_name().startswith('znver'):
        assert not default['zmm']
    assert wide['J'] == default['J']          # bit for bit (hex of every cost)
    J = np.array([float.fromhex(j) for j in wide['J']])
    # the tuned ones fly; runs that ended at one point (the nested warm start) share a cost
    n_tuned = len(J) - 25
    assert np.all(J[:n_tuned] < 1e3) and wide['distinct'] >= 30
    assert len(set(wide['J'][:n_tuned])) == wide['distinct'] - 25


def test_no_switch_once_numba_has_fixed_its_target():
    from numba import njit

    from quad_tuning.vector_width import use_wide_vectors, wide_vectors
    njit(lambda v: v + 1.0)(1.0)              # the target is fixed from here on
    before = wide_vectors()
    assert use_wide_vectors() == before == wide_vectors()
