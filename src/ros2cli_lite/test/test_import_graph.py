"""
The modules of ros2cli_lite import one way: no module imports one that imports it back.

Reads every module's imports (also those inside functions) from its source, builds the graph of
ros2cli_lite imports and looks for a cycle.
"""
import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / 'ros2cli_lite'


def imports_of(path):
    """Return the ros2cli_lite modules `path` imports anywhere in its source."""
    found = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module:
            if node.module == 'ros2cli_lite':
                found |= {a.name for a in node.names}
            elif node.module.startswith('ros2cli_lite.'):
                found.add(node.module.split('.')[1])
        elif isinstance(node, ast.Import):
            found |= {a.name.split('.')[1] for a in node.names
                      if a.name.startswith('ros2cli_lite.')}
    return found


def find_cycle(graph):
    """Return one import cycle as a list of modules, or None."""
    state = {}

    def visit(module, stack):
        state[module] = 'open'
        for dep in sorted(graph.get(module, ())):
            if state.get(dep) == 'open':
                return stack[stack.index(dep):] + [dep]
            if dep not in state:
                cycle = visit(dep, stack + [dep])
                if cycle:
                    return cycle
        state[module] = 'done'
        return None

    for module in sorted(graph):
        if module not in state:
            cycle = visit(module, [module])
            if cycle:
                return cycle
    return None


def test_find_cycle_sees_a_cycle():
    assert find_cycle({'a': {'b'}, 'b': {'c'}, 'c': {'a'}}) == ['a', 'b', 'c', 'a']
    assert find_cycle({'a': {'b'}, 'b': set()}) is None


def test_ros2cli_lite_imports_run_one_way():
    graph = {p.stem: imports_of(p) - {p.stem} for p in PACKAGE.glob('*.py')}
    assert 'topic_echo' in graph['topic']
    assert find_cycle(graph) is None, ' -> '.join(find_cycle(graph))
