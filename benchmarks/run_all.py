"""
`make bench`: run every benchmarks/bench_*.py, print one table, write results/bench.json.

Each bench script is run in its own process as `python bench_x.py --out FILE` and writes a flat
JSON object {figure: {"value", "unit", "target", "runs"}}; this harness adds "machine" and merges.
A script that fails is reported (its figures are missing) and makes the harness exit non-zero.
"""
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
RESULTS = HERE.parent / 'results'


def machine():
    """Describe this machine in one line: CPU model, cores, memory, Python."""
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path('/proc/cpuinfo').read_text().splitlines():
            if line.startswith('model name'):
                cpu = line.split(':', 1)[1].strip()
                break
    except OSError:
        pass
    mem_gib = os.sysconf('SC_PAGE_SIZE') * os.sysconf('SC_PHYS_PAGES') / 2**30
    return f'{cpu}, {os.cpu_count()} cores, {mem_gib:.0f} GiB, Python {platform.python_version()}'


def run_script(script, only):
    """Run one bench script; return (figures dict, error string or None, seconds)."""
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / 'figures.json'
        argv = [sys.executable, str(script), '--out', str(out)] + (['--quick'] if only else [])
        start = time.monotonic()
        proc = subprocess.run(argv, cwd=HERE.parent)
        seconds = time.monotonic() - start
        if proc.returncode != 0 or not out.exists():
            return {}, f'{script.name} exited {proc.returncode}', seconds
        return json.loads(out.read_text()), None, seconds


def main(argv):
    quick = '--quick' in argv
    names = [a for a in argv if not a.startswith('--')]
    scripts = sorted(HERE.glob('bench_*.py'))
    if names:
        scripts = [s for s in scripts if any(n in s.stem for n in names)]
    if not scripts:
        print('No benchmark scripts found in benchmarks/.')
        return 1
    RESULTS.mkdir(exist_ok=True)
    path = RESULTS / 'bench.json'
    merged = json.loads(path.read_text()) if path.exists() else {}
    where = machine()
    errors = []
    for script in scripts:
        print(f'== {script.name} ==', flush=True)
        figures, error, seconds = run_script(script, quick)
        print(f'   ({seconds:.1f} s)')
        if error:
            errors.append(error)
        for name, fig in figures.items():
            fig['machine'] = where
            merged[name] = fig
    path.write_text(json.dumps(merged, indent=2, sort_keys=True) + '\n')
    print(f"\n{'figure':<40}{'value':>14}  {'unit':<16}{'target':<14}{'runs':>6}")
    for name in sorted(merged):
        fig = merged[name]
        value = fig.get('value')
        shown = 'n/a' if value is None else f'{value:.4g}'
        print(f"{name:<40}{shown:>14}  {fig.get('unit', ''):<16}"
              f"{str(fig.get('target', '')):<14}{fig.get('runs', ''):>6}")
    print(f'\nmachine: {where}\nwritten: {path}')
    for error in errors:
        print(f'FAILED: {error}')
    return 1 if errors else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
