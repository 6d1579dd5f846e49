"""`ros2 run quad_plant_sim sim_graph`: a params file's variant wins unless --variant is given.

The graph is started as the README writes it (through `ros2 run`), and the controller's
variant and gains file are read back through its parameter services.
"""
from conftest import ROOT, spin_until
import pytest
from rcl_interfaces.srv import GetParameters


def _controller_values(node, names, timeout=30.0):
    cli = node.create_client(GetParameters, '/attitude_controller/get_parameters')
    assert spin_until(node, cli.service_is_ready, timeout), 'no /attitude_controller'
    future = cli.call_async(GetParameters.Request(names=names))
    assert spin_until(node, future.done, 10.0)
    return [v.string_value for v in future.result().values]


@pytest.mark.parametrize('extra,variant,gains', [
    ([], 'pid', 'config/tuned/pid.yaml'),
    (['--variant', 'it2_fopid'], 'it2_fopid', 'config/tuned/it2_fopid.yaml'),
])
def test_params_file_variant_wins_unless_variant_is_given(start_process, rclpy_node, extra,
                                                          variant, gains):
    graph = start_process('ros2', 'run', 'quad_plant_sim', 'sim_graph', '--mode', 'lockstep',
                          '--no-player', '--params-file', str(ROOT / 'config/tuned/pid.yaml'),
                          *extra)
    got = _controller_values(rclpy_node, ['variant', 'gains_file'])
    assert got == [variant, gains], graph.log()
    assert 'started setpoint_player' not in graph.log()
    assert graph.alive()
