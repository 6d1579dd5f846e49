"""Every command in the README's code blocks exists and parses; every file and link exists.

A command is checked as far as it can be without side effects: `make T` has a rule T (make -n),
`python -m M args` accepts `args --help`, `ros2 run P E` resolves through the ament index like
ros2cli (and its argparse options parse), `ros2 <verb> <sub>` accepts `--help`, a
`--params-file F` exists and every `-p name:=value` is a parameter the node declares.
"""
import os
from pathlib import Path
import re
import shlex
import subprocess
import sys

from ament_index_python.packages import get_package_prefix
import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / 'README.md'
ARGPARSE_EXECUTABLES = {('quad_plant_sim', 'sim_graph'),
                        ('quad_serial_bridge', 'virtual_arduino')}


def code_blocks(text):
    """Return the fenced (```) and indented code blocks of `text`, each a list of lines."""
    blocks, block, fenced, lang, prev_blank = [], None, False, '', True
    for raw in text.splitlines():
        if raw.startswith('```'):
            fenced, lang = (not fenced), raw[3:].strip()
            block = [] if fenced else None
            if fenced and lang in ('', 'bash', 'sh', 'console'):
                blocks.append(block)
            continue
        if fenced:
            block.append(raw)
        elif raw.startswith('    ') and raw.strip() and (prev_blank or block is not None):
            if block is None:
                block = []
                blocks.append(block)
            block.append(raw.strip())
        else:
            block = None
        prev_blank = not raw.strip()
    return blocks


def commands(text):
    """Return [(cwd, argv)] for every `&&`-separated command; `cd` holds within its block."""
    out = []
    for block in code_blocks(text):
        cwd = ROOT
        for line in block:
            for part in line.split('&&'):
                argv = shlex.split(part, comments=True)
                if not argv:
                    continue
                if argv[0] == 'cd':
                    cwd = cwd / argv[1]
                out.append((cwd, argv))
    return out


def _run(argv, cwd=ROOT, timeout=120):
    return subprocess.run(argv, cwd=cwd, capture_output=True, text=True, timeout=timeout,
                          env=os.environ.copy())


def _declared_parameters(package, exe):
    """Return the parameter names the node `package/exe` declares (None: not known here)."""
    if (package, exe) == ('quad_attitude_control', 'controller'):
        from quad_attitude_control import gain_sources, params, supply
        return set(params.SPECS) | set(gain_sources.SPECS) | set(supply.SPECS) | {'use_sim_time'}
    if (package, exe) == ('quad_tuning', 'gwo_tuner'):
        from quad_tuning.tuner_node import PARAMETERS
        return {name for name, *_ in PARAMETERS} | {'use_sim_time'}
    return None


def check_ros_args(package, exe, args, cwd=ROOT):
    """Check `--params-file F` exists (from where the block stands) and every `-p` is declared."""
    declared = _declared_parameters(package, exe)
    for i, a in enumerate(args):
        if a == '--params-file':
            assert (cwd / args[i + 1]).is_file(), f'{args[i + 1]} does not exist in {cwd}'
        if a == '-p' and declared is not None:
            name = args[i + 1].split(':=')[0]
            assert name in declared, f'{package}/{exe} declares no parameter {name!r}'


def check(cwd, argv):
    """Assert that one README command exists and parses."""
    head = argv[0]
    if head == 'cd':
        assert cwd.is_dir(), f'cd {argv[1]}: no such folder'
    elif head == 'source':
        assert (cwd / argv[1]).is_file(), f'{argv[1]} does not exist'
    elif head == 'make':
        rest = list(argv[1:])
        if rest[:1] == ['-C']:                 # make -C DIR: the block's folder stays put
            cwd = cwd / rest[1]
            assert cwd.is_dir(), f'make -C {rest[1]}: no such folder'
            rest = rest[2:]
        for target in rest:
            if '=' in target:
                continue
            res = _run(['make', '-n', target, 'OBJDIR=/tmp/readme_make_n'], cwd=cwd)
            assert 'No rule to make target' not in res.stderr, f'make {target}: {res.stderr}'
    elif head == 'python' and argv[1] == '-m':
        res = _run([sys.executable, *argv[1:], '--help'])
        assert res.returncode == 0, f'{" ".join(argv)} --help: {res.stderr[-800:]}'
    elif head == 'ros2' and argv[1] == 'run':
        package, exe, args = argv[2], argv[3], argv[4:]
        path = Path(get_package_prefix(package)) / 'lib' / package / exe
        assert path.is_file() and os.access(path, os.X_OK), f'ros2 run {package} {exe}: {path}'
        if (package, exe) in ARGPARSE_EXECUTABLES:
            res = _run([str(path), *args, '--help'])
            assert res.returncode == 0, f'{" ".join(argv)} --help: {res.stderr[-800:]}'
        if '--ros-args' in args:
            check_ros_args(package, exe, args[args.index('--ros-args') + 1:], cwd)
    elif head == 'ros2':
        verb = [a for a in argv[1:3] if not a.startswith('-')]
        res = _run(['ros2', *verb, '--help'])
        assert res.returncode == 0, f'ros2 {" ".join(verb)} --help: {res.stderr[-800:]}'
        for a in argv:
            if re.fullmatch(r'\w+/(msg|srv)/\w+', a):
                pkg, kind, name = a.split('/')
                mod = __import__(f'{pkg}.{kind}', fromlist=[name])
                assert hasattr(mod, name), f'{a} is not an installed interface'
    else:
        pytest.fail(f'the README runs {head!r}, which this test does not know how to check')


def test_readme_code_blocks_have_commands():
    cmds = commands(README.read_text())
    heads = {argv[0] for _, argv in cmds}
    assert {'make', 'ros2', 'python', 'source'} <= heads, heads
    assert len(cmds) >= 15


@pytest.mark.parametrize('cwd,argv', commands(README.read_text()),
                         ids=lambda v: ' '.join(v)[:60] if isinstance(v, list) else '')
def test_readme_command(cwd, argv):
    check(cwd, argv)


def test_readme_links_and_files_exist():
    text = README.read_text()
    for target in re.findall(r'\]\(([^)#\s]+)', text):
        if '://' not in target:
            assert (ROOT / target).exists(), f'README links to missing {target}'
    for path in re.findall(r'`((?:config|scripts|src|docs|test|benchmarks)/[^`*<>\s]+)`', text):
        assert (ROOT / path).exists(), f'README names missing {path}'


def test_readme_is_short():
    assert len(README.read_text().splitlines()) <= 200


def test_docs_links_exist():
    for doc in [*(ROOT / 'docs').glob('*.md'), *(ROOT / 'src').glob('*/README.md')]:
        for target in re.findall(r'\]\(([^)#\s]+)', doc.read_text()):
            if '://' not in target:
                assert (doc.parent / target).exists(), f'{doc.name} links to missing {target}'


def test_firmware_size_in_docs_is_the_build():
    """docs/stand.md's flash and RAM figures are what `make size` prints for the firmware."""
    fw = ROOT / 'src/quad_serial_bridge/firmware/quad_stand'
    res = _run(['make', 'OBJDIR=/tmp/readme_fw_size', 'size'], cwd=fw, timeout=300)
    assert res.returncode == 0, res.stderr[-800:]
    flash = re.search(r'Program:\s+(\d+) bytes', res.stdout).group(1)
    ram = re.search(r'Data:\s+(\d+) bytes', res.stdout).group(1)
    doc = (ROOT / 'docs/stand.md').read_text()
    m = re.search(r'flash ([\d ]+) B of 32 768.*?static RAM ([\d ]+) B', doc, re.S)
    assert m, 'docs/stand.md states no flash / RAM figures'
    assert (m.group(1).replace(' ', ''), m.group(2).replace(' ', '')) == (flash, ram)
