"""
The isolation the integration tests rely on: every pytest process holds a ROS domain of its own.

conftest.py locks one domain per process (a lock file each), also in each pytest-xdist worker,
which inherits the controller's environment and with it the domain picked there: two workers on
one domain would see each other's nodes (`make test` runs test/ with several workers).
"""
import fcntl
import os
import subprocess

import conftest
from conftest import PYTHON, ROOT

# A conftest that runs this folder's conftest.py (its domain pick) and a test that writes the
# domain each worker ends up with into DOMAIN_PROBE_DIR/<worker id>.
PROBE_CONFTEST = '''
import importlib.util
spec = importlib.util.spec_from_file_location('project_conftest', {path!r})
project_conftest = importlib.util.module_from_spec(spec)
spec.loader.exec_module(project_conftest)
'''
PROBE = '''
import os


def test_write_domain():
    out = os.environ['DOMAIN_PROBE_DIR']
    with open(os.path.join(out, os.environ['PYTEST_XDIST_WORKER']), 'w') as f:
        f.write(os.environ['ROS_DOMAIN_ID'])
'''


def _lock_is_held(domain):
    fd = os.open(f'/tmp/quad_attitude_control_ros_domain_{domain}.lock', os.O_RDWR)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError:
        return True
    finally:
        os.close(fd)
    return False


def test_this_process_runs_on_the_domain_it_locked():
    if conftest.LOCKED_DOMAIN is None:          # the caller chose ROS_DOMAIN_ID: kept as it is
        assert 'PYTEST_XDIST_WORKER' not in os.environ
        return
    assert os.environ['ROS_DOMAIN_ID'] == conftest.LOCKED_DOMAIN
    # flock locks belong to the open file: another open of the same file is refused.
    assert _lock_is_held(conftest.LOCKED_DOMAIN)


def test_each_xdist_worker_gets_its_own_domain(tmp_path):
    tests = tmp_path / 'probe'
    tests.mkdir()
    (tests / 'conftest.py').write_text(PROBE_CONFTEST.format(path=str(ROOT / 'test' /
                                                                      'conftest.py')))
    (tests / 'test_probe.py').write_text(PROBE)
    out = tmp_path / 'domains'
    out.mkdir()
    env = {k: v for k, v in os.environ.items()
           if k not in ('ROS_DOMAIN_ID', 'PYTEST_XDIST_WORKER', 'PYTEST_XDIST_WORKER_COUNT')}
    env['DOMAIN_PROBE_DIR'] = str(out)
    run = subprocess.run([PYTHON, '-m', 'pytest', '-q', '-p', 'no:cacheprovider', '-n', '2',
                          '--dist', 'each', str(tests)],
                         cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stdout + run.stderr
    domains = {p.name: p.read_text() for p in out.iterdir()}
    assert sorted(domains) == ['gw0', 'gw1'], domains
    assert domains['gw0'] != domains['gw1'], domains
