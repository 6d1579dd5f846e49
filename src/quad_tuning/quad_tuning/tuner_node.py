"""
The /gwo_tuner node: `ros2 run quad_tuning gwo_tuner --ros-args -p variant:=all ...`.

Runs the tuning study of quad_tuning.tune (GWO, Eqs. (30)-(37), on the cost of Eq. (38)) once
with its parameters, logs progress (iteration, best cost, evaluations/s, time left) and writes
the tuned parameter files, statistics, curves and Wilcoxon p-values, then exits. With
`evaluator: graph` every candidate is flown through the running graph (/attitude_controller
parameters, ~/reset, /attitude_setpoint, /attitude) by this node; with `batch` the graph is
not needed.
"""
import shlex
import sys

import rclpy
from rcl_interfaces.msg import IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node

from . import tune

# name, default, description (a single place declares the node's parameters)
PARAMETERS = (
    ('variant', 'all', "Variant to tune: a name, a comma list, 'fuzzy' or 'all'."),
    ('agents', 30, 'GWO search agents per run (paper: 30).'),
    ('iterations', 100, 'GWO iterations per run (paper: 100).'),
    ('runs', 30, 'Independent seeded runs per variant (paper: 30).'),
    ('seed', 1, 'Study seed; run r uses SeedSequence(seed, spawn_key=(r,)).'),
    ('evaluator', 'batch', 'batch (in-process, all candidates at once) or graph (the graph).'),
    ('scenario', 'pulse', 'Scenario name in config/scenarios or a YAML path.'),
    ('bounds_file', '', 'Bounds YAML (one variant only); empty: config/tuning/<variant>.yaml.'),
    ('schedule', 'quadratic', 'k schedule: quadratic (Eq. 37) or linear (original GWO).'),
    ('out_dir', '', 'Output folder; empty: config/tuned.'),
)


class GwoTuner(Node):
    """Declares the study parameters; `run()` performs the study."""

    def __init__(self):
        """Declare and validate the parameters."""
        super().__init__('gwo_tuner')
        for name, default, text in PARAMETERS:
            desc = ParameterDescriptor(description=text)
            if isinstance(default, int):
                low = 0 if name == 'seed' else (3 if name == 'agents' else 1)
                desc.integer_range = [IntegerRange(from_value=low, to_value=2 ** 31 - 1)]
            self.declare_parameter(name, default, desc)
        self.add_on_set_parameters_callback(self._validate)
        reason = self._check({n: self.get_parameter(n).value for n, _, _ in PARAMETERS})
        if reason:
            raise ValueError(reason)

    @staticmethod
    def _check(values):
        try:
            variants = tune.parse_variants(values['variant'])
        except ValueError as exc:
            return str(exc)
        if values['evaluator'] not in ('batch', 'graph'):
            return f"evaluator must be batch or graph, got {values['evaluator']!r}."
        if values['schedule'] not in ('quadratic', 'linear'):
            return f"schedule must be quadratic or linear, got {values['schedule']!r}."
        if values['bounds_file'] and len(variants) > 1:
            return 'bounds_file applies to one variant; set variant to one name.'
        return None

    def _validate(self, params):
        values = {n: self.get_parameter(n).value for n, _, _ in PARAMETERS}
        values.update({p.name: p.value for p in params})
        reason = self._check(values)
        return SetParametersResult(successful=reason is None, reason=reason or '')

    def run(self, executor):
        """Run the study with the current parameters; return the cross-variant summary."""
        v = {n: self.get_parameter(n).value for n, _, _ in PARAMETERS}
        options = {}
        if v['evaluator'] == 'graph':
            options = {'node': self, 'executor': executor}
        command = 'ros2 run quad_tuning gwo_tuner --ros-args ' + ' '.join(
            f'-p {n}:={shlex.quote(str(v[n]))}' for n, _, _ in PARAMETERS if v[n] != '')
        self.get_logger().info(f'tuning {v["variant"]}: {v["runs"]} runs x {v["agents"]} agents'
                               f' x {v["iterations"]} iterations, {v["evaluator"]} evaluator')
        return tune.run(tune.parse_variants(v['variant']), v['agents'], v['iterations'],
                        v['runs'], v['seed'], v['evaluator'], v['scenario'],
                        v['bounds_file'] or None, v['out_dir'] or None, v['schedule'],
                        command, sink=self.get_logger().info, evaluator_options=options)


def main(args=None):
    """Start the node, run the study, print the summary, exit."""
    rclpy.init(args=args)
    try:
        node = GwoTuner()
    except ValueError as exc:
        print(f'gwo_tuner: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    code = 0
    try:
        total = node.run(executor)
        for name, s in total['variants'].items():
            node.get_logger().info(f'{name}: best {s["best"]:.4f} median {s["median"]:.4f} '
                                   f'worst {s["worst"]:.4f} deg s')
    except (ValueError, RuntimeError) as exc:
        node.get_logger().error(str(exc))
        code = 1
    except KeyboardInterrupt:
        code = 130
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return code


if __name__ == '__main__':
    sys.exit(main())
