"""
HIL and FIL figures: cost against the DDS simulation, FIL speed, latency per hop.

`python benchmarks/bench_hil.py --out F.json [--quick]` runs `python -m quad_experiments.hil`
twice, --path hil (virtual board, real time) and --path fil (quad_stand.elf in simavr, on its
simulated time), each with the PID preset on the pulse scenario's first 10 s (--quick: 6 s),
held-out noise seeds 1000 and 1001, and reads their report.json:
hil_episode_cost_ratio / fil_episode_cost_ratio: mean J (Eq. 38) of the path over the mean J
of the batch simulation (bit-identical to the lockstep DDS graph) on the same seeds and span;
fil_realtime_factor: the median over the flight's seconds of simulated / wall time (>= 1 is
real time); hil_latency_<hop>_p50_ms / _p99_ms: the latency of each hop measured in the HIL
run (report.md of quad_experiments.hil says how); load_1min: `uptime` at the start.
"""
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import benchlib


def fly(path, duration, out):
    """Run the runner; return its report.json."""
    cmd = [sys.executable, '-m', 'quad_experiments.hil', '--path', path, '--variants', 'pid',
           '--seeds', '2', '--duration', str(duration), '--out', str(out)]
    subprocess.run(cmd, check=True, timeout=3600)
    return json.loads((Path(out) / 'report.json').read_text())


def main():
    """Fly both paths, print and save the figures."""
    args = benchlib.parse_args(__doc__.strip().splitlines()[0])
    duration = 6.0 if args.quick else 10.0
    load = os.getloadavg()[0]
    figures = {}
    with tempfile.TemporaryDirectory() as tmp:
        for path in ('hil', 'fil'):
            doc = fly(path, duration, Path(tmp) / path)
            s = doc['summary']['pid']
            n = len(s['J_per_seed'])
            ratio = (sum(s['J_per_seed']) / n) / (sum(s['sim_J_per_seed']) / n)
            figures[f'{path}_episode_cost_ratio'] = benchlib.figure(ratio, 'x', '~1', n)
            if path == 'fil':
                f = [e['realtime_factor'] for e in doc['episodes'].values()]
                figures['fil_realtime_factor'] = benchlib.figure(min(f), 'x', '>= 1', n)
            for hop, v in doc['settings'].get('latency_ms', {}).items():
                for q in ('p50', 'p99'):
                    figures[f'{path}_latency_{hop}_{q}'] = benchlib.figure(v[q], 'ms', '', v['n'])
    figures['hil_load_1min'] = benchlib.figure(load, '', '', 1)
    benchlib.emit(figures, args.out)


if __name__ == '__main__':
    main()
