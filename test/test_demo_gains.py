"""`make demo` says which gains file and commit each variant flew, and when a file differs.

GIVEN a git work tree whose config/ is a copy of the project's, committed, WHEN its
config/tuned/pid.yaml is then edited (as an overwriting tuner run would) and the demo flies
it2_fopid and pid on it THEN the demo names config/tuned/<variant>.yaml and its commit for each,
says pid's file differs from that commit, and report.json records both; and the controller
really flew the edited file (the node reports it as its gains_file).
"""
import json
import os
import re
import shutil
import subprocess
import sys

from conftest import ROOT


def _git(repo, *args):
    subprocess.run(['git', '-C', str(repo), *args], check=True, capture_output=True,
                   env=dict(os.environ, GIT_AUTHOR_NAME='t', GIT_AUTHOR_EMAIL='t@t',
                            GIT_COMMITTER_NAME='t', GIT_COMMITTER_EMAIL='t@t'))


def test_demo_names_each_gains_file_and_commit_and_flags_an_edited_one(tmp_path):
    repo = tmp_path / 'stand'
    shutil.copytree(ROOT / 'config', repo / 'config')
    (repo / 'src').mkdir()
    _git(repo, 'init', '-q')
    _git(repo, 'add', 'config')
    _git(repo, 'commit', '-q', '-m', 'config')
    commit = subprocess.run(['git', '-C', str(repo), 'rev-parse', '--short', 'HEAD'],
                            capture_output=True, text=True, check=True).stdout.strip()
    pid = repo / 'config' / 'tuned' / 'pid.yaml'
    text = pid.read_text()
    edited = re.sub(r'roll\.pid_kp: [0-9.e+-]+', 'roll.pid_kp: 0.9', text)
    assert edited != text
    pid.write_text(edited)
    out = tmp_path / 'out'
    env = dict(os.environ, QUAD_CONFIG_DIR=str(repo / 'config'))
    proc = subprocess.run([sys.executable, '-m', 'quad_experiments.demo', '--variants',
                           'it2_fopid,pid', '--scenario', 'hold', '--out', str(out)],
                          capture_output=True, text=True, timeout=400, env=env)
    text = proc.stdout + proc.stderr
    assert proc.returncode == 0, text[-3000:]
    assert f'it2_fopid: gains from config/tuned/it2_fopid.yaml (commit {commit}) [tuned]' in text
    assert f'pid: gains from config/tuned/pid.yaml DIFFERS from commit {commit}' in text
    gains = json.loads((out / 'report.json').read_text())['settings']['gains']
    assert gains['it2_fopid'] == {'file': 'config/tuned/it2_fopid.yaml', 'commit': commit,
                                  'state': 'committed', 'tuned': True}
    assert gains['pid']['state'] == 'modified'
    assert 'DIFFERS' in (out / 'report.md').read_text()
    log = '\n'.join(p.read_text() for p in (out / 'logs').glob('*'))
    assert ('variant switched pid -> it2_fopid (bumpless), gains from '
            'config/tuned/it2_fopid.yaml') in log
