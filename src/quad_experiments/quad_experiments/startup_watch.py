"""
What the graph's nodes are doing while the demo waits for them: a line every few seconds.

A first run compiles the numba kernels of plant_sim and attitude_controller before they offer
their services (minutes on two busy cores). Each node logs `compiling <what>` before and
`<what> compiled in N s` after (plant_sim_node._compile_stand, controller_node._compile_law);
this module reads those lines from the nodes' logs and says, with the elapsed time, which
kernel each node is compiling, so the wait is never silent.
"""
import re
import time
from pathlib import Path

_COMPILING = re.compile(r'compiling (.+?)(?: \(cached|$)')
_COMPILED = re.compile(r'compiled in (\d+) s')


def node_state(log_path):
    """Return what a node's log says it is doing: 'starting', 'compiling X', 'ready (X s)'."""
    try:
        text = Path(log_path).read_text(errors='replace')
    except OSError:
        return 'starting'
    state = 'starting'
    for line in text.splitlines():
        done = _COMPILED.search(line)
        busy = _COMPILING.search(line)
        if done:
            state = f'compiled in {done.group(1)} s'
        elif busy:
            state = f'compiling {busy.group(1).strip()}'
    return state


def status_line(elapsed_s, states):
    """Return the ticker line: elapsed wall time and each node's state."""
    minutes, seconds = divmod(int(elapsed_s), 60)
    parts = '; '.join(f'{name}: {state}' for name, state in states.items())
    return f'  waiting {minutes}:{seconds:02d} - {parts}'


class Ticker:
    """Writes status_line every `every_s` seconds (tty: one line rewritten in place)."""

    def __init__(self, out, logs, every_s=5.0, clock=time.monotonic, start=None):
        self.out, self.logs, self.every_s, self.clock = out, logs, every_s, clock
        self.start = clock() if start is None else start
        self.last = None

    def tick(self):
        """Write the line if `every_s` passed since the last one; return it (or None)."""
        now = self.clock()
        if self.last is not None and now - self.last < self.every_s:
            return None
        self.last = now
        states = {name: node_state(path) for name, path in self.logs.items()}
        line = status_line(now - self.start, states)
        tty = self.out.isatty()
        self.out.write(('\r' + line + '\033[K') if tty else line + '\n')
        self.out.flush()
        return line

    def done(self):
        """End the rewritten line on a terminal."""
        if self.last is not None and self.out.isatty():
            self.out.write('\n')
            self.out.flush()
