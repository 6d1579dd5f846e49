"""Move multi-line docstring summaries to the second line (pep257 D213, as ament_pep257 asks).

Usage: python scripts/docstring_d213.py FILE...   (rewrites the files in place)
"""
import re
import sys

OPENER = re.compile(r'^(\s*)(r?)"""(\S.*)$')


def fix(text):
    """Return `text` with every multi-line docstring's summary moved below the quotes."""
    out = []
    for line in text.split('\n'):
        m = OPENER.match(line)
        if m and '"""' not in m.group(3):
            indent, prefix, rest = m.groups()
            out.append(f'{indent}{prefix}"""')
            out.append(f'{indent}{rest}')
        else:
            out.append(line)
    return '\n'.join(out)


if __name__ == '__main__':
    for path in sys.argv[1:]:
        with open(path) as f:
            old = f.read()
        new = fix(old)
        if new != old:
            with open(path, 'w') as f:
                f.write(new)
            print(f'fixed {path}')
