"""scripts/test_summary.py: the totals of `make test` from every JUnit file of every pass."""
import subprocess

from conftest import PYTHON, ROOT

CASE = '<testcase classname="{c}" name="{n}" time="1.0">{body}</testcase>'


def _junit(path, cases, failures=0, skipped=0):
    path.parent.mkdir(parents=True, exist_ok=True)
    body = ''.join(CASE.format(c=c, n=n, body=b) for c, n, b in cases)
    path.write_text(f'<?xml version="1.0"?><testsuites><testsuite name="pytest" errors="0" '
                    f'failures="{failures}" skipped="{skipped}" tests="{len(cases)}">{body}'
                    '</testsuite></testsuites>')


def test_rows_sum_the_passes_and_each_skip_names_its_reason(tmp_path):
    skip = '<skipped type="pytest.skip" message="SCHED_FIFO not permitted here: EPERM"/>'
    _junit(tmp_path / 'integration' / 'pytest-parallel.xml',
           [('test.a', 't1', ''), ('test.a', 't2', ''), ('test.b', 't3', skip)], skipped=1)
    _junit(tmp_path / 'integration' / 'pytest-serial.xml', [('test.c', 't4', '')])
    _junit(tmp_path / 'quad_x' / 'pytest.xml', [('quad_x.test', 't5', '')])
    run = subprocess.run([PYTHON, str(ROOT / 'scripts' / 'test_summary.py'), str(tmp_path)],
                         capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    rows = {line.split()[0]: line.split()[1:] for line in run.stdout.splitlines()
            if line.strip() and line.split()[0] in ('integration', 'quad_x', 'total')}
    assert rows == {'integration': ['3', '0', '1'], 'quad_x': ['1', '0', '0'],
                    'total': ['4', '0', '1']}
    assert 'skipped: test.b::t3: SCHED_FIFO not permitted here: EPERM' in run.stdout


def test_a_failure_in_any_pass_fails_the_summary(tmp_path):
    _junit(tmp_path / 'integration' / 'pytest-parallel.xml', [('test.a', 't1', '')])
    _junit(tmp_path / 'integration' / 'pytest-serial.xml',
           [('test.c', 't2', '<failure message="late"/>')], failures=1)
    run = subprocess.run([PYTHON, str(ROOT / 'scripts' / 'test_summary.py'), str(tmp_path)],
                         capture_output=True, text=True)
    assert run.returncode == 1
    assert '1 passed, 1 failed, 0 skipped' in run.stdout
