"""
Controller benchmarks: step time per variant, batch throughput, IT2 vs pyit2fls, GL error.

    python benchmarks/bench_controller.py --out results/bench_controller.json
Figures (flat JSON, see docs/TEAM_NOTES.md): controller_step_us_<variant> (median, batch of
one, 3 axes, through AttitudeLaw.step as the node calls it), controller_candidate_steps_per_s
(batch of 900, law_step_parallel on all threads, one call per step from Python: includes the
thread start/join of every step, which dominates on a loaded machine),
controller_candidate_steps_per_s_episode (the tuner's shape: blocks of 150 candidates on all
threads, each block stepping law_step_t 200 times inside compiled code), it2_eval_us (one 49-rule
exact evaluation inside compiled code) and it2_eval_call_us (the same called from Python), the
pyit2fls speedups (pyit2fls 0.9.0 runs in its own venv .venv-bench, created here if missing, as
a subprocess; its KM_algorithm output is first checked equal to ours to 1e-12 on random
interval sets), and the fractional operators' measured errors (fractional_errors). `--parts`
runs a subset (e.g. `--parts step,batch,fractional`). A figure that cannot be measured is null
with the reason. Measured here: on the real system's firing intervals pyit2fls's
KM_algorithm is off the brute-force oracle by up to 8e-9 (its iteration stops on
isclose(abs_tol=1e-6)), ours by 6e-16; pyit2fls_own_path_max_abs_diff shows it.
"""
import argparse
import json
import math
import os
from pathlib import Path
import statistics
import subprocess
import sys
import time

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'src' / 'quad_attitude_control'))

from numba import njit, prange  # noqa: E402
import yaml  # noqa: E402

from quad_attitude_control import fractional as fr  # noqa: E402
from quad_attitude_control import fuzzy as fz  # noqa: E402
from quad_attitude_control import variants as v  # noqa: E402
from quad_attitude_control.law import AttitudeLaw  # noqa: E402
from quad_attitude_control.packing import new_memory, new_outputs, pack_params  # noqa: E402
from quad_attitude_control.params import VARIANTS  # noqa: E402

BENCH_VENV = ROOT / '.venv-bench'
PARTS = ('step', 'batch', 'it2', 'fractional')
HW = 0.05


def fig(value, unit, target, runs, note=None):
    """Return one figure in the TEAM_NOTES format (value None + note when not measured)."""
    out = {'value': None if value is None else float(value), 'unit': unit, 'target': target,
           'runs': int(runs)}
    if note:
        out['note'] = note
    return out


def preset(variant):
    """Return the parameter dict of config/controller/<variant>.yaml."""
    text = (ROOT / 'config' / 'controller' / f'{variant}.yaml').read_text()
    return yaml.safe_load(text)['attitude_controller']['ros__parameters']


def step_times(variant, n=20000):
    """Return per-call times [us] of AttitudeLaw.step, batch of one, on a moving input."""
    law = AttitudeLaw(variant, preset(variant))
    r = np.zeros(3)
    y = np.zeros(3)
    w = np.zeros(3)
    times = []
    for k in range(n + 200):
        r[0] = r[1] = 0.26 if (k // 100) % 2 else 0.0
        y[:] = 0.1 * math.sin(0.05 * k), 0.1 * math.cos(0.05 * k), 0.01 * math.sin(0.01 * k)
        w[:] = 0.3 * math.cos(0.05 * k), -0.3 * math.sin(0.05 * k), 0.0
        t0 = time.perf_counter_ns()
        law.step(r, y, w)
        t1 = time.perf_counter_ns()
        if k >= 200:
            times.append((t1 - t0) / 1000.0)
    return times


def _batch(variant, n):
    """Return (vid, P, M, r, y, yd, esc, sig): n preset candidates and their kernel arrays."""
    rng = np.random.default_rng(0)
    vid, P = pack_params(variant, [preset(variant)] * n)
    esc, sig = new_outputs(n)
    return (vid, P, new_memory(P), rng.normal(0, 0.2, (n, 3)), np.zeros((n, 3)),
            np.zeros((n, 3)), esc, sig)


def batch_throughput(variant, n=900, steps=200, repeats=3, parallel=True):
    """Return the best candidate-steps/s over `repeats` runs of `steps` kernel steps."""
    vid, P, M, r, y, yd, esc, sig = _batch(variant, n)
    block = (n + 1) // 2

    def run():
        if parallel:
            v.law_step_parallel(vid, P, M, r, y, yd, esc, sig, block)
        else:
            v.law_step(vid, P, M, r, y, yd, esc, sig)
    run()
    best = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(steps):
            y[:, 0] = 0.1 * math.sin(0.05 * k)
            run()
        best = max(best, n * steps / (time.perf_counter() - t0))
    return best


@njit(cache=True, parallel=True)
def _episodes(vid, P, M, r, y, yd, esc, sig, block, steps):
    # As the batch evaluator: each block keeps its transposed P, M for the whole episode and
    # steps law_step_t without signals.
    n = P.shape[0]
    for b in prange((n + block - 1) // block):
        a = b * block
        z = min(a + block, n)
        PT = np.ascontiguousarray(P[a:z].T)
        MT = np.ascontiguousarray(M[a:z].T)
        no_signals = np.empty((v.NSIG, 1))
        for k in range(steps):
            for i in range(a, z):
                y[i, 0] = 0.1 * math.sin(0.05 * k)
            v.law_step_t(vid, PT, MT, z - a, r[a:z], y[a:z], yd[a:z], esc[a:z], no_signals,
                         False)
        M[a:z] = MT.T


def episode_throughput(variant, n=900, steps=200, repeats=3, block=150):
    """Return the best candidate-steps/s of whole multi-step episodes per block (tuner shape)."""
    vid, P, M, r, y, yd, esc, sig = _batch(variant, n)
    _episodes(vid, P, M, r, y, yd, esc, sig, block, 2)
    best = 0.0
    for _ in range(repeats):
        t0 = time.perf_counter()
        _episodes(vid, P, M, r, y, yd, esc, sig, block, steps)
        best = max(best, n * steps / (time.perf_counter() - t0))
    return best


def system(seed=0):
    """Return (packed MFs, the raw MF arrays) of the Table 4 IT2-FLC+FOPID roll system."""
    p = preset('it2_fopid')
    arrays = [p[f'roll.mf_{x}_{k}'] for x in ('v1', 'v2')
              for k in ('centers', 'sigma_upper', 'sigma_lower')]
    packed = np.zeros(fz.MF_SIZE)
    fz.pack_mfs(packed, *arrays)
    return packed, arrays


@njit(cache=True)
def _eval_loop(p, xs):
    acc = 0.0
    for i in range(xs.shape[0]):
        w, _, _ = fz.it2_eval(p, 0, xs[i, 0], xs[i, 1], 0.05)
        acc += w
    return acc


def it2_times(packed, xs):
    """Return (in-kernel us per evaluation, median Python-call us per evaluation)."""
    _eval_loop(packed, xs[:10])
    best = math.inf
    for _ in range(5):
        t0 = time.perf_counter()
        _eval_loop(packed, xs)
        best = min(best, (time.perf_counter() - t0) / len(xs) * 1e6)
    calls = []
    for x in xs[:5000]:
        t0 = time.perf_counter_ns()
        fz.it2_eval(packed, 0, x[0], x[1], 0.05)
        calls.append((time.perf_counter_ns() - t0) / 1000.0)
    return best, statistics.median(calls)


PYIT2FLS_SCRIPT = r'''
import json, sys, time, statistics
import numpy as np
from pyit2fls import IT2Mamdani, IT2FS, gaussian_mf, trapezoid_mf, zero_mf, \
    product_t_norm, max_s_norm, KM_algorithm
job = json.load(sys.stdin)
c1, su1, sl1, c2, su2, sl2 = [np.array(a) for a in job['mfs']]
hw = job['hw']
def sets(c, su, sl):
    dom = np.linspace(-1.5, 1.5, 301)
    return [IT2FS(dom, gaussian_mf, [c[i], su[i], 1.0], gaussian_mf, [c[i], sl[i], 1.0])
            for i in range(7)]
A1, A2 = sets(c1, su1, sl1), sets(c2, su2, sl2)
dom = np.linspace(-1.2, 1.2, 2401)
Y = [IT2FS(dom, trapezoid_mf, [y - hw, y - hw, y + hw, y + hw, 1.0], zero_mf, [])
     for y in -1.0 + np.arange(7) / 3.0]
fls = IT2Mamdani(product_t_norm, max_s_norm, method='CoSet', algorithm='KM')
fls.add_input_variable('v1'); fls.add_input_variable('v2'); fls.add_output_variable('w')
for i in range(7):
    for j in range(7):
        fls.add_rule([('v1', A1[i]), ('v2', A2[j])], [('w', Y[min(max(i + j - 3, 0), 6)])])
xs = np.array(job['inputs'])
api, api_out = [], []
for x in xs[:job['n_api']]:
    t0 = time.perf_counter()
    tr = fls.evaluate({'v1': x[0], 'v2': x[1]})
    api.append(time.perf_counter() - t0)
    api_out.append(list(tr['w']))
yl = -1.0 + np.array([min(max(i + j - 3, 0), 6) for i in range(7) for j in range(7)]) / 3.0
own, km_out = [], []
for x in xs[:job['n_km']]:
    t0 = time.perf_counter()
    u = [a.umf(x[0], a.umf_params) for a in A1]; l = [a.lmf(x[0], a.lmf_params) for a in A1]
    u2 = [a.umf(x[1], a.umf_params) for a in A2]; l2 = [a.lmf(x[1], a.lmf_params) for a in A2]
    iv = np.array([[yl[7 * i + j] - hw, yl[7 * i + j] + hw, product_t_norm(l[i], l2[j]),
                    product_t_norm(u[i], u2[j])] for i in range(7) for j in range(7)])
    out = KM_algorithm(iv)
    own.append(time.perf_counter() - t0)
    km_out.append([float(out[0]), float(out[1])])
check = [list(KM_algorithm(np.array(iv))) for iv in job['km_check']]
print(json.dumps({'api_us': statistics.median(api) * 1e6, 'api_runs': len(api),
                  'api_out': api_out, 'own_km_us': statistics.median(own) * 1e6,
                  'own_runs': len(own), 'own_out': km_out, 'check': check}))
'''


def ensure_bench_venv():
    """Create .venv-bench with pyit2fls 0.9.0 if missing; return its python or (None, reason)."""
    py = BENCH_VENV / 'bin' / 'python'
    probe = [str(py), '-c', 'import pyit2fls']
    if py.exists() and subprocess.run(probe, capture_output=True).returncode == 0:
        return py, None
    try:
        subprocess.run([sys.executable, '-m', 'venv', str(BENCH_VENV)], check=True,
                       capture_output=True)
        subprocess.run([str(py), '-m', 'pip', 'install', '-q', 'pyit2fls==0.9.0'], check=True,
                       capture_output=True, timeout=600)
    except (subprocess.SubprocessError, OSError) as exc:
        return None, f'pyit2fls 0.9.0 could not be installed into .venv-bench: {exc}'
    if subprocess.run(probe, capture_output=True).returncode != 0:
        return None, 'pyit2fls 0.9.0 installed but does not import in .venv-bench.'
    return py, None


def km_check_cases(rng, n=300):
    """Return random 49-rule interval sets [yl, yr, f_lower, f_upper] and our (w_l, w_r)."""
    k = fz.RULE_TABLE.ravel()
    ylo, yhi = fz.consequents(HW)
    cases, ours = [], []
    for _ in range(n):
        fu = rng.uniform(0, 1, 49) * (rng.uniform(size=49) > 0.3)
        fl = fu * rng.uniform(0, 1, 49)
        if fu.sum() == 0:
            continue
        fu7, fl7 = np.bincount(k, fu, 7), np.bincount(k, fl, 7)
        ours.append(fz.km_exact(fu7, fl7, ylo, yhi))
        cases.append(np.column_stack([ylo[k], yhi[k], fl, fu]).tolist())
    return cases, ours


def pyit2fls_figures(packed, arrays, xs, our_call_us):
    """Return the pyit2fls figures (speedups and the KM agreement)."""
    py, reason = ensure_bench_venv()
    runs_api, runs_km = 20, 1000
    if py is None:
        return {'it2_vs_pyit2fls_api_speedup': fig(None, 'x', '>= 500', 0, reason),
                'it2_vs_pyit2fls_km_speedup': fig(None, 'x', '>= 30', 0, reason)}
    rng = np.random.default_rng(11)
    cases, ours = km_check_cases(rng)
    job = {'mfs': [list(map(float, a)) for a in arrays], 'hw': HW, 'inputs': xs[:2000].tolist(),
           'n_api': runs_api, 'n_km': runs_km, 'km_check': cases}
    proc = subprocess.run([str(py), '-c', PYIT2FLS_SCRIPT], input=json.dumps(job),
                          capture_output=True, text=True, timeout=1800)
    if proc.returncode != 0:
        reason = 'pyit2fls run failed: ' + proc.stderr.strip().splitlines()[-1]
        return {'it2_vs_pyit2fls_api_speedup': fig(None, 'x', '>= 500', 0, reason),
                'it2_vs_pyit2fls_km_speedup': fig(None, 'x', '>= 30', 0, reason)}
    res = json.loads(proc.stdout)
    km_diff = float(np.max(np.abs(np.array(res['check']) - np.array(ours))))
    own_diff = max(abs(a - b) for x, out in zip(xs, res['own_out'])
                   for a, b in zip(fz.it2_eval(packed, 0, x[0], x[1], HW)[1:], out))
    api_diff = max(abs(a - b) for x, out in zip(xs, res['api_out'])
                   for a, b in zip(fz.it2_eval(packed, 0, x[0], x[1], HW)[1:], out))
    out = {
        'pyit2fls_km_max_abs_diff': fig(km_diff, '', '<= 1e-12', len(cases)),
        'pyit2fls_own_path_max_abs_diff': fig(own_diff, '', '<= 1e-12', runs_km),
        'pyit2fls_api_path_max_abs_diff': fig(api_diff, '', 'close (discretised)', runs_api),
        'pyit2fls_api_us': fig(res['api_us'], 'us', '', res['api_runs']),
        'pyit2fls_own_km_us': fig(res['own_km_us'], 'us', '', res['own_runs']),
    }
    if km_diff > 1e-12:
        why = f'pyit2fls KM_algorithm differs from ours by {km_diff:.3g} > 1e-12.'
        out['it2_vs_pyit2fls_api_speedup'] = fig(None, 'x', '>= 500', 0, why)
        out['it2_vs_pyit2fls_km_speedup'] = fig(None, 'x', '>= 30', 0, why)
        return out
    out['it2_vs_pyit2fls_api_speedup'] = fig(res['api_us'] / our_call_us, 'x', '>= 500',
                                             res['api_runs'])
    out['it2_vs_pyit2fls_km_speedup'] = fig(res['own_km_us'] / our_call_us, 'x', '>= 30',
                                            res['own_runs'])
    return out


FRACTIONAL_ORDERS = (0.01, 0.05, 0.3, 0.5, 0.7, 0.95, 1.0, 1.05, 1.3, 1.5, 1.7, 1.95, 1.99)


@njit(cache=True)
def _run_operator(p, x, derivative, ts):
    # fractional.derivative_step / integral_step over a whole signal, fresh memory.
    m = np.zeros(fr.MS_SIZE)
    y = np.empty(len(x))
    for k in range(len(x)):
        if derivative:
            y[k] = fr.derivative_step(p, 0, m, 0, x[k], k == 0, ts)
        else:
            y[k] = fr.integral_step(p, 0, m, 0, x[k], ts, False)
    return y


def _operator(kind, order, x, ts):
    """Return (ours, exact full-memory GL) of D^order or I^order of the samples x."""
    p = np.zeros(fr.OP_SIZE)
    if kind == 'D':
        fr.pack_derivative(p, order, ts)
        return _run_operator(p, x, True, ts), fr.full_gl(fr.caputo_input(x, order), order, ts)
    fr.pack_integral(p, order, ts)
    return _run_operator(p, x, False, ts), fr.full_gl(x, -order, ts)


def _worst_relative(ours, ref, t):
    """Return max |ours - ref| / |ref| over t >= 1 s (ref = 0 must be matched exactly)."""
    zero = ref == 0.0
    if np.any(ours[zero] != 0.0):
        return math.inf
    sel = (t >= 1.0) & ~zero
    return float(np.max(np.abs(ours[sel] - ref[sel]) / np.abs(ref[sel]))) if sel.any() else 0.0


def _vs_full_gl(seconds, with_pulse, ts=0.02):
    """Return {(kind, order): worst relative error} over constant, step (and pulse) inputs."""
    n = int(round(seconds / ts))
    t = np.arange(n) * ts
    inputs = [np.full(n, 0.26), 0.26 * (t >= 2.0)]
    if with_pulse:
        inputs.append(0.26 * ((t % 10.0 >= 2.0) & (t % 10.0 < 6.0)))
    out = {}
    for kind in ('D', 'I'):
        for order in FRACTIONAL_ORDERS:
            out[kind, order] = max(_worst_relative(*_operator(kind, order, x, ts), t)
                                   for x in inputs)
        print(f'  {kind}^order vs full GL over {seconds / 3600:g} h: done', file=sys.stderr)
    return out


def _closed_form_errors(ts):
    """Return {case: pointwise relative error for 1 <= t <= 30 s} of D^mu t^2 and I^lambda 1."""
    t = np.arange(int(round(30.0 / ts)) + 1) * ts
    sel = t >= 1.0 - 1e-9
    out = {}
    for order in FRACTIONAL_ORDERS:
        p = np.zeros(fr.OP_SIZE)
        fr.pack_derivative(p, order, ts)
        d = _run_operator(p, t * t, True, ts)
        exact = 2.0 / math.gamma(3.0 - order) * t ** (2.0 - order)
        out['D', order] = float(np.max(np.abs(d[sel] - exact[sel]) / exact[sel]))
        if order != 1.0:            # I^1 is the rectangle integrator itself: exact
            p = np.zeros(fr.OP_SIZE)
            fr.pack_integral(p, order, ts)
            i = _run_operator(p, np.ones(len(t)), False, ts)
            exact = (t + ts) ** order / math.gamma(order + 1.0)
            out['I', order] = float(np.max(np.abs(i[sel] - exact[sel]) / exact[sel]))
    return out


def fractional_errors():
    """
    Return the fractional operators' measured errors (DESIGN 10: <= 0.5 % vs full GL, 1 h).

    vs full GL: the same discretisation with the whole memory (fractional.full_gl, exact),
    relative at every sample t >= 1 s, worst over the orders FRACTIONAL_ORDERS and the inputs
    constant, step and pulse (1 h, 180 000 samples) or constant and step (6 h). Closed forms:
    D^mu t^2 = 2 t^(2-mu)/Gamma(3-mu) and I^lambda 1 = t^lambda/Gamma(1+lambda) pointwise for
    1 s <= t <= 30 s at 50 Hz, and the observed order of convergence log2(e(h)/e(h/2)) over
    h = 0.02, 0.01, 0.005, 0.0025 s (the discretisation error, not the memory's).
    """
    out = {}
    hour = _vs_full_gl(3600.0, True)
    six = _vs_full_gl(6 * 3600.0, False)
    for kind, name in (('D', 'd'), ('I', 'i')):
        worst = max((e, o) for (k, o), e in hour.items() if k == kind)
        out[f'fractional_{name}_vs_full_gl_1h_error_pct'] = fig(
            100 * worst[0], '% (t >= 1 s)', '<= 0.5', len(FRACTIONAL_ORDERS) * 3,
            f'worst at order {worst[1]}; constant, step, pulse')
        worst = max((e, o) for (k, o), e in six.items() if k == kind)
        out[f'fractional_{name}_vs_full_gl_6h_error_pct'] = fig(
            100 * worst[0], '% (t >= 1 s)', '', len(FRACTIONAL_ORDERS) * 2,
            f'worst at order {worst[1]}; constant, step')
    steps = (0.02, 0.01, 0.005, 0.0025)
    errs = [_closed_form_errors(h) for h in steps]
    worst = max((e, k, o) for (k, o), e in errs[0].items())
    out['fractional_closed_form_error_pct_pointwise'] = fig(
        100 * worst[0], '% (1 s <= t <= 30 s)', '', len(errs[0]),
        f'worst {worst[1]}^{worst[2]} at 50 Hz')
    orders = [math.log2(errs[-2][c] / errs[-1][c]) for c in errs[0]]
    out['fractional_closed_form_convergence_order'] = fig(
        min(orders), 'order in h (min)', '1 (first-order GL)', len(orders),
        f'max {max(orders):.3f}; h = {", ".join(map(str, steps))} s')
    return out


def main():
    """Run every figure, print a table, write the JSON file."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--out', default=str(ROOT / 'results' / 'bench_controller.json'))
    ap.add_argument('--quick', action='store_true',
                    help='accepted for make bench --quick; the figures take ~1 min anyway')
    ap.add_argument('--parts', default=','.join(PARTS),
                    help=f'comma-separated subset of {",".join(PARTS)} (default: all)')
    args = ap.parse_args()
    parts = set(args.parts.split(','))
    if not parts <= set(PARTS):
        ap.error(f'unknown part(s) {", ".join(sorted(parts - set(PARTS)))}; '
                 f'choose from {", ".join(PARTS)}')
    figures = {}
    if 'step' in parts:
        figures.update(step_figures())
    if 'batch' in parts:
        figures.update(batch_figures())
    if 'it2' in parts:
        figures.update(it2_figures())
    if 'fractional' in parts:
        figures.update(fractional_errors())
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    Path(args.out).write_text(json.dumps(figures, indent=2) + '\n')
    for name, f in figures.items():
        value = 'null' if f['value'] is None else f'{f["value"]:.6g}'
        print(f'{name:45s} {value:>14s} {f["unit"]:20s} {f["target"]:10s} {f.get("note", "")}')


def step_figures():
    """Return controller_step_us_<variant> for every variant."""
    figures = {}
    for variant in VARIANTS:
        times = step_times(variant)
        target = '<= 30' if variant == 'adaptive_it2_nl_fopid' else ''
        figures[f'controller_step_us_{variant}'] = fig(statistics.median(times), 'us', target,
                                                       len(times))
    return figures


def batch_figures():
    """Return the batch throughput figures of adaptive_it2_nl_fopid."""
    figures = {}
    tput = batch_throughput('adaptive_it2_nl_fopid')
    figures['controller_candidate_steps_per_s'] = fig(tput, 'candidate-steps/s', '>= 3e6', 3)
    figures['controller_candidate_steps_per_s_serial'] = fig(
        batch_throughput('adaptive_it2_nl_fopid', parallel=False), 'candidate-steps/s', '', 3)
    ep = episode_throughput('adaptive_it2_nl_fopid')
    figures['controller_candidate_steps_per_s_episode'] = fig(
        ep, 'candidate-steps/s', '>= 3e6', 3, f'load average {os.getloadavg()[0]:.1f}')
    figures['controller_paper_protocol_s'] = fig(5.4e8 / max(tput, ep), 's (controller only)',
                                                 '', 3)
    return figures


def it2_figures():
    """Return the IT2 evaluation times and the pyit2fls comparison."""
    figures = {}
    packed, arrays = system()
    xs = np.random.default_rng(3).uniform(-1, 1, (100000, 2))
    kernel_us, call_us = it2_times(packed, xs)
    figures['it2_eval_us'] = fig(kernel_us, 'us', '', len(xs))
    figures['it2_eval_call_us'] = fig(call_us, 'us', '', 5000)
    figures.update(pyit2fls_figures(packed, arrays, xs, call_us))
    return figures


if __name__ == '__main__':
    main()
