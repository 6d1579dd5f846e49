"""Print passed/failed/skipped per package from the JUnit files colcon and pytest wrote.

Every `<build>/<name>/pytest*.xml` counts for the row `<name>` (the integration tests write one
file per pass: parallel and serial). Each skipped test is listed with its reason.
Exit status 1 when anything failed or errored, or when no test ran at all.
"""
import sys
import xml.etree.ElementTree as ET
from pathlib import Path


def counts(xml_path):
    root = ET.parse(xml_path).getroot()
    suites = [root] if root.tag == 'testsuite' else list(root.iter('testsuite'))
    total = {'tests': 0, 'failures': 0, 'errors': 0, 'skipped': 0}
    for suite in suites:
        for key in total:
            total[key] += int(suite.get(key, 0))
    return total


def skips(xml_path):
    """Return (test id, reason) of every skipped test case of one JUnit file."""
    out = []
    for case in ET.parse(xml_path).getroot().iter('testcase'):
        skipped = case.find('skipped')
        if skipped is not None:
            out.append((f"{case.get('classname')}::{case.get('name')}",
                        skipped.get('message', '') or (skipped.text or '').strip()))
    return out


def main(build_dir):
    rows, skipped = [], []
    files = sorted(Path(build_dir).glob('*/pytest*.xml'))
    for name in sorted({f.parent.name for f in files}):
        c = {'tests': 0, 'failures': 0, 'errors': 0, 'skipped': 0}
        for xml_path in (f for f in files if f.parent.name == name):
            for key, value in counts(xml_path).items():
                c[key] += value
            skipped += skips(xml_path)
        passed = c['tests'] - c['failures'] - c['errors'] - c['skipped']
        rows.append((name, passed, c['failures'] + c['errors'], c['skipped']))
    print(f"\n{'package':<24}{'passed':>8}{'failed':>8}{'skipped':>9}")
    for name, p, f, s in rows:
        print(f'{name:<24}{p:>8}{f:>8}{s:>9}')
    tp, tf, ts = (sum(r[i] for r in rows) for i in (1, 2, 3))
    print(f"{'total':<24}{tp:>8}{tf:>8}{ts:>9}")
    print(f'{tp} passed, {tf} failed, {ts} skipped')
    for test, reason in skipped:
        print(f'skipped: {test}: {reason}')
    return 1 if tf or tp == 0 else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else 'build'))
