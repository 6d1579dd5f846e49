"""Print passed/failed/skipped per package from the JUnit files colcon and pytest wrote.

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


def main(build_dir):
    rows = []
    for xml_path in sorted(Path(build_dir).glob('*/pytest.xml')):
        c = counts(xml_path)
        passed = c['tests'] - c['failures'] - c['errors'] - c['skipped']
        rows.append((xml_path.parent.name, passed, c['failures'] + c['errors'], c['skipped']))
    print(f"\n{'package':<24}{'passed':>8}{'failed':>8}{'skipped':>9}")
    for name, p, f, s in rows:
        print(f'{name:<24}{p:>8}{f:>8}{s:>9}')
    tp, tf, ts = (sum(r[i] for r in rows) for i in (1, 2, 3))
    print(f"{'total':<24}{tp:>8}{tf:>8}{ts:>9}")
    print(f'{tp} passed, {tf} failed, {ts} skipped')
    return 1 if tf or tp == 0 else 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else 'build'))
