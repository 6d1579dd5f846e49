"""
Where a file in the project came from: the git commit that last changed it.

And whether the copy on disk differs from that commit (`make demo` says so for each variant's
gains file).
"""
from pathlib import Path
import subprocess


def _git(root, *args):
    try:
        res = subprocess.run(['git', '-C', str(root), *args], capture_output=True, text=True,
                             timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return None
    return res.stdout.strip() if res.returncode == 0 else None


def git_source(path):
    """
    Return {'file', 'commit', 'state'} of `path` in its git work tree.

    state is 'committed' (equal to the last commit that changed it), 'modified', 'untracked' or
    'no git' (not in a git work tree); commit is the short hash of that last commit.
    """
    path = Path(path).resolve()
    root = _git(path.parent, 'rev-parse', '--show-toplevel')
    if root is None:
        return {'file': str(path), 'commit': None, 'state': 'no git'}
    rel = str(path.relative_to(Path(root).resolve()))
    commit = _git(root, 'log', '-1', '--format=%h', '--', rel) or None
    status = _git(root, 'status', '--porcelain', '--', rel) or ''
    if commit is None or status.startswith('??'):
        state = 'untracked'
    else:
        state = 'modified' if status else 'committed'
    return {'file': rel, 'commit': commit, 'state': state}


def code_version(root=None):
    """
    Return {'commit', 'dirty'} of the project's code (git HEAD, full hash).

    dirty: whether tracked files differ from HEAD (untracked results and caches do not count);
    both None outside a git work tree.
    """
    root = Path(root or __file__).resolve()
    root = root if root.is_dir() else root.parent
    commit = _git(root, 'rev-parse', 'HEAD')
    if commit is None:
        return {'commit': None, 'dirty': None}
    status = _git(root, 'status', '--porcelain', '--untracked-files=no')
    return {'commit': commit, 'dirty': None if status is None else bool(status)}


def describe(source):
    """Return one sentence naming a file's origin (`git_source`), warning when it differs."""
    f, c, s = source['file'], source['commit'], source['state']
    if s == 'committed':
        return f'{f} (commit {c})'
    if s == 'modified':
        return (f'{f} DIFFERS from commit {c} (uncommitted changes: git diff -- {f}); '
                'the results use the file on disk')
    if s == 'untracked':
        return f'{f} (not committed to git: the results use the file on disk)'
    return f'{f} (not in a git work tree)'
