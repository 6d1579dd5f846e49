"""
The identification flight through the real graph, then `python -m quad_identification`.

GIVEN the lockstep graph (plant_sim + attitude_controller as separate processes over DDS) on
the default stand WHEN the demo flies config/scenarios/identify.yaml with the PID and records
the MCAP bag THEN identify reads that bag and recovers the stand it never saw: inertias and
motor constant within 5 %, friction within 25 %, the one sample of sensor delay; and the
written file is one the plant_sim node accepts.
"""
import subprocess
import sys

from conftest import spin_until
from quad_identification import fit
from quad_identification.params_file import load_plant_params
from quad_plant_sim.params import resolve
from quad_tuning.batch_eval import default_plant_params


def test_identify_a_bag_flown_through_the_graph(tmp_path, start_node, rclpy_node):
    demo = subprocess.run(
        [sys.executable, '-m', 'quad_experiments.demo', '--scenario', 'identify', '--variants',
         'pid', '--out', str(tmp_path / 'demo')], capture_output=True, text=True, timeout=400)
    assert demo.returncode == 0, demo.stdout[-2000:] + demo.stderr[-2000:]
    out = tmp_path / 'plant_sim.graph.yaml'
    ident = subprocess.run(
        [sys.executable, '-m', 'quad_identification', str(tmp_path / 'demo' / 'bags' / 'pid'),
         '--out', str(out), '--quiet'], capture_output=True, text=True, timeout=300)
    assert ident.returncode == 0, ident.stdout[-2000:] + ident.stderr[-2000:]
    truth, twin = resolve(default_plant_params()), resolve(load_plant_params(out))
    for name in fit.INERTIAS + ('model.motor_torque_constant',):
        assert abs(twin[name] / truth[name] - 1) <= 0.05, (name, twin[name], truth[name])
    for name in fit.VISCOUS + fit.COULOMB:
        assert abs(twin[name] / truth[name] - 1) <= 0.25, (name, twin[name], truth[name])
    assert twin['sensor.delay_samples'] == truth['sensor.delay_samples'] == 1
    # The plant_sim node loads the written file as it loads the default.
    plant = start_node('quad_plant_sim', 'plant_sim', '--ros-args', '--params-file', str(out))
    assert spin_until(rclpy_node, lambda: 'plant_sim' in rclpy_node.get_node_names(), 30.0)
    assert plant.alive(), plant.log()
