"""
`make demo`: fly the four fuzzy variants and the PID baseline through the simulated graph.

Writes results/demo/ (report.md, report.json, figures, one rosbag2 per variant).
"""
import importlib.util
import sys

NEEDED = {
    'quad_plant_sim.plant_sim_node': 'the stand simulator (plant_sim)',
    'quad_attitude_control.controller_node': 'the controller node',
    'quad_scenarios.scenario': 'the scenarios',
    'quad_scenarios.metrics': 'the metrics',
}


def missing_parts():
    """Return the descriptions of the graph parts that are not installed yet."""
    return [what for module, what in NEEDED.items() if importlib.util.find_spec(module) is None]


def main(argv=None):
    """Run the demo, or say in one sentence what is missing."""
    missing = missing_parts()
    if missing:
        print('make demo would start plant_sim (lockstep) + attitude_controller, fly each variant '
              'on the pulse scenario and write results/demo/, but ' + ', '.join(missing)
              + ' do not exist yet.', file=sys.stderr)
        return 2
    from quad_experiments.demo_run import run_demo
    return run_demo(argv if argv is not None else sys.argv[1:])


if __name__ == '__main__':
    sys.exit(main())
