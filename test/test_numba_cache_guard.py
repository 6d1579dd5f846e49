"""scripts/numba_cache_guard.sh: a change to any kernel package's source drops numba's caches.

numba checks only the stamp of the file that defines a kernel; a merge that edits a module the
kernel inlines left stale kernels that computed the old law. The guard (sourced by env.sh) must
drop the caches then, and keep them when nothing changed.
"""
import subprocess
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ('quad_attitude_control', 'quad_plant_sim', 'quad_tuning', 'quad_experiments',
            'quad_identification')


def _tree(tmp_path):
    for pkg in PACKAGES:
        d = tmp_path / 'src' / pkg / pkg
        (d / '__pycache__').mkdir(parents=True)
        (d / 'kernel.py').write_text('X = 1\n')
    return tmp_path


def _caches(root):
    return sorted(p.name for p in (root / 'src').rglob('*.nb[ic]'))


def _guard(root):
    subprocess.run(['bash', '-c', f'set -euo pipefail; source {ROOT}/scripts/numba_cache_guard.sh;'
                    f' _qac_numba_cache_guard {root}'], check=True)


def _cache(root, pkg='quad_tuning'):
    d = root / 'src' / pkg / pkg / '__pycache__'
    (d / 'batch_eval.f-1.py311.nbi').write_text('index')
    (d / 'batch_eval.f-1.py311.1.nbc').write_text('code')


def test_caches_kept_while_the_sources_stay_the_same(tmp_path):
    root = _tree(tmp_path)
    _guard(root)
    _cache(root)
    _guard(root)
    assert len(_caches(root)) == 2


def test_an_edit_to_an_inlined_module_drops_every_cache(tmp_path):
    root = _tree(tmp_path)
    _guard(root)
    _cache(root)
    # the kernel is defined in quad_tuning; the edit is in the law package it inlines
    (root / 'src' / 'quad_attitude_control' / 'quad_attitude_control' / 'kernel.py').write_text(
        'X = 2\n')
    _guard(root)
    assert _caches(root) == []
    _cache(root)
    _guard(root)
    assert len(_caches(root)) == 2      # the new stamp is kept
