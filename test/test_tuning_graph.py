"""
Batch vs graph evaluator: the same candidates on a noise-free plant agree within 1 % (DESIGN §7).

Real processes on an isolated domain: plant_sim (lockstep, config/plant_sim.yaml, noise off)
and attitude_controller; the graph evaluator sets each candidate through SetParameters, resets
controller and plant, plays `pulse` on /attitude_setpoint and computes Eq. (38) from /attitude.
The batch evaluator flies the same candidates in-process.
"""
import sys

import pytest
from conftest import ROOT

for pkg in ('quad_tuning', 'quad_scenarios', 'quad_logging', 'quad_attitude_control',
            'quad_plant_sim'):
    sys.path.insert(0, str(ROOT / 'src' / pkg))

from quad_tuning import batch_eval, design, gwo  # noqa: E402
from quad_tuning.graph_eval import GraphEvaluator  # noqa: E402

PLANT_FILE = str(ROOT / 'config' / 'plant_sim.yaml')


def _candidates(space, n, seed):
    """
    Return the best vectors of n short seeded GWO runs (batch) and their batch costs.

    Candidates that track the pulses: a marginally stable one amplifies any difference (one
    sample of message timing) into more than 1 % of its cost.
    """
    ev = batch_eval.BatchEvaluator(space, 'pulse', noise=False)
    res = gwo.minimize(ev, space.lower, space.upper, agents=12, iterations=12, runs=n,
                       seed=seed, bounded=True)
    return res.best_x, ev(res.best_x)


def test_batch_and_graph_costs_agree_within_one_percent(start_node, rclpy_node):
    start_node('quad_plant_sim', 'plant_sim', '--ros-args', '--params-file', PLANT_FILE,
               '-p', 'mode:=lockstep', '-p', 'sensor.noise:=false')
    # the controller's watchdog runs on the steady clock: on a loaded machine a lockstep round
    # trip can exceed its 0.1 s default and reset the law mid-episode, so it is widened here
    start_node('quad_attitude_control', 'controller', '--ros-args', '-p', 'use_sim_time:=true',
               '-p', 'watchdog_s:=10.0')
    graph = None
    checked = 0
    for variant, n in (('pid', 2), ('adaptive_it2_nl_fopid', 2), ('it2_fopid', 1)):
        space = design.load_space(variant)
        X, batch = _candidates(space, n, 5)
        if graph is None:
            graph = GraphEvaluator(space, 'pulse', rclpy_node, rclpy_node.executor_for_test,
                                   timeout_s=240.0, wait_s=30.0)
        graph.space = space
        flown = graph(X)
        for jb, jg in zip(batch, flown):
            assert abs(jg - jb) <= 0.01 * jb, (variant, jb, jg)
            checked += 1
    assert checked == 5
    assert graph.episodes == 5


@pytest.mark.serial
def test_lockstep_episode_does_not_depend_on_machine_load(start_node, rclpy_node):
    """
    One candidate flown through the lockstep graph twice, the second time with two busy
    processes competing for the two cores: the same cost to the last bit, equal to the batch
    evaluator's within 1e-9 (the whole setpoint schedule is queued before the plant moves).
    """
    import subprocess
    start_node('quad_plant_sim', 'plant_sim', '--ros-args', '--params-file', PLANT_FILE,
               '-p', 'mode:=lockstep', '-p', 'sensor.noise:=false')
    start_node('quad_attitude_control', 'controller', '--ros-args', '-p', 'use_sim_time:=true',
               '-p', 'watchdog_s:=10.0')
    space = design.load_space('it2_fopid')
    X, batch = _candidates(space, 1, 7)
    graph = GraphEvaluator(space, 'pulse', rclpy_node, rclpy_node.executor_for_test,
                           timeout_s=240.0, wait_s=30.0)
    quiet = graph(X)[0]
    hogs = [subprocess.Popen([sys.executable, '-c', 'while True: pass']) for _ in range(2)]
    try:
        loaded = graph(X)[0]
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()
    assert loaded == quiet, (quiet, loaded)
    assert abs(quiet - batch[0]) <= 1e-9 * batch[0], (batch[0], quiet)
