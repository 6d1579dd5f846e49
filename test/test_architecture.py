"""
The packages' imports run one way and docs/architecture.md shows them as they are.

GIVEN the real src/ WHEN `python scripts/architecture.py --check` runs THEN it passes; and on a
small tree made here, the same checker fails on an upward import, an import circle between
modules (lazy imports included), an imported package that package.xml does not declare, and a
diagram that no longer matches the imports.
"""
import importlib.util
import subprocess
import sys

from conftest import ROOT

_spec = importlib.util.spec_from_file_location('architecture',
                                               ROOT / 'scripts' / 'architecture.py')
arch = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(arch)

XML = '<package format="3"><name>{0}</name>{1}</package>\n'


def make_package(src, name, files, depends=()):
    """Write a package `name` under `src` with {module: text} and package.xml depends."""
    folder = src / name
    (folder / name).mkdir(parents=True)
    deps = ''.join(f'<exec_depend>{d}</exec_depend>' for d in depends)
    (folder / 'package.xml').write_text(XML.format(name, deps))
    (folder / name / '__init__.py').write_text('')
    for module, text in files.items():
        (folder / name / f'{module}.py').write_text(text)


def small_tree(tmp_path):
    """Return a src/ of a law, a plant above it and tuning above that, as the layers say."""
    src = tmp_path / 'src'
    make_package(src, 'quad_attitude_control', {'law': 'import math\n'})
    make_package(src, 'quad_plant_sim', {'model': 'from quad_attitude_control import law\n'},
                 ['quad_attitude_control'])
    make_package(src, 'quad_tuning', {'tune': 'from .gwo import step\n', 'gwo': 'step = 1\n'},
                 ['quad_plant_sim'])
    return src


def test_the_project_imports_run_one_way_and_the_diagram_is_current():
    proc = subprocess.run([sys.executable, str(ROOT / 'scripts' / 'architecture.py'), '--check'],
                          capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    doc = (ROOT / 'docs' / 'architecture.md').read_text()
    for name in arch.packages(ROOT / 'src'):
        assert f'`{name}`' in doc


def test_a_tree_that_keeps_the_rules_passes(tmp_path):
    src = small_tree(tmp_path)
    assert arch.problems(src) == []
    _, _, edges = arch.graph(src)
    assert ('quad_tuning.tune', 'quad_tuning.gwo') in edges      # relative import resolved
    assert ('quad_plant_sim.model', 'quad_attitude_control.law') in edges


def test_an_upward_import_fails(tmp_path):
    src = small_tree(tmp_path)
    (src / 'quad_attitude_control' / 'quad_attitude_control' / 'law.py').write_text(
        'def f():\n    from quad_tuning import tune\n    return tune\n')
    found = arch.problems(src)
    assert any('quad_attitude_control.law imports quad_tuning.tune' in p and 'upward' in p
               for p in found), found


def test_an_import_circle_fails_even_through_a_lazy_import(tmp_path):
    src = small_tree(tmp_path)
    (src / 'quad_tuning' / 'quad_tuning' / 'gwo.py').write_text(
        'def f():\n    from . import tune\n    return tune\n')
    assert 'import circle: quad_tuning.gwo <-> quad_tuning.tune' in arch.problems(src)


def test_an_undeclared_dependency_fails(tmp_path):
    src = small_tree(tmp_path)
    (src / 'quad_tuning' / 'quad_tuning' / 'gwo.py').write_text(
        'from quad_attitude_control.law import math\n')
    found = arch.problems(src)
    assert any('quad_tuning/package.xml does not depend on quad_attitude_control' in p
               for p in found), found


def test_a_stale_diagram_fails_the_check_and_the_command_renews_it(tmp_path):
    small_tree(tmp_path)
    (tmp_path / 'docs').mkdir()
    doc = tmp_path / 'docs' / 'architecture.md'
    doc.write_text('# prose kept\n')
    assert arch.main(['--check', '--root', str(tmp_path)]) == 1       # no diagram yet
    assert arch.main(['--root', str(tmp_path)]) == 0
    text = doc.read_text()
    assert text.startswith('# prose kept\n') and 'quad_tuning -->|1| quad_plant_sim' not in text
    assert 'quad_plant_sim -->|1| quad_attitude_control' in text
    assert arch.main(['--check', '--root', str(tmp_path)]) == 0
    model = tmp_path / 'src' / 'quad_tuning' / 'quad_tuning' / 'gwo.py'
    model.write_text('from quad_plant_sim import model\n')              # a new arrow
    assert arch.main(['--check', '--root', str(tmp_path)]) == 1
    assert doc.read_text() == text                                      # --check writes nothing
    assert arch.main(['--root', str(tmp_path)]) == 0
    assert 'quad_tuning -->|1| quad_plant_sim' in doc.read_text()
