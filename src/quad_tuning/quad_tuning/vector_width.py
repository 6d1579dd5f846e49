"""
The vector width of the tuner's compiled loops (numba, LLVM).

numba compiles for the host CPU, but on Intel cores with AVX-512 LLVM keeps loops at 256-bit
vectors (its "prefer-256-bit" tuning: 512-bit code can lower the clock of mixed workloads). The
batch evaluator's episode loop is long, all floating point and vectorised across candidates; with
512-bit vectors the tuning protocol ran about 10 % faster on this project's 2-core AVX-512 machine
(docs/performance.md, "The paper protocol"). No compiled loop allows reassociation, so every
candidate gets the same IEEE operations in the same order at either width: the costs are
bit-identical (checked on the committed config/tuned best vectors and on the whole fuzzy
protocol).

`use_wide_vectors()` allows 512-bit vectors for this process if numba has not fixed its target
yet: it does so when it first compiles, loads from its cache, or when a module with a numba
intrinsic is imported (quad_attitude_control.fpenv, imported by every kernel module). The tuner
calls it (quad_tuning.tune.run, which imports the kernels only after it) and records the result
in each summary (`vector_bits`); so does benchmarks/bench_tuning.py. QUAD_TUNING_VECTOR_BITS=256,
NUMBA_CPU_NAME or NUMBA_CPU_FEATURES keep numba's own choice. Child processes (the nodes) are not
affected.
"""
import os


def _target_fixed():
    # The CPU target context (and with it the codegen and its features) exists from then on.
    from numba.core import registry
    return '_toplevel_target_context' in registry.cpu_target.__dict__


def wide_vectors():
    """Return True if numba in this process may use 512-bit vectors (AVX-512, preference off)."""
    from numba.core import config
    features = (config.CPU_FEATURES or '').split(',')
    return '+avx512f' in features and '-prefer-256-bit' in features


def use_wide_vectors():
    """Allow 512-bit vectors on an AVX-512 host unless told not to; return wide_vectors()."""
    from numba.core import config
    keep = (os.environ.get('QUAD_TUNING_VECTOR_BITS', '').strip() == '256'
            or config.CPU_NAME or config.CPU_FEATURES)
    if not keep and not _target_fixed():
        import llvmlite.binding as llvm
        features = llvm.get_host_cpu_features()
        if features.get('avx512f', False):
            config.CPU_FEATURES = features.flatten() + ',-prefer-256-bit'
    return wide_vectors()
