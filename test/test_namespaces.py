"""
Two stands side by side: two namespaced simulated graphs at once on one ROS domain (issue 16).

`sim_graph --namespace stand1` and `--namespace stand2` (real time, PID preset) each start
plant_sim + attitude_controller + setpoint_player with relative names under their namespace.
Each controller gets only its own stand's attitude: the graph says who publishes and
subscribes what, and every /standN/esc_command answers (carries the stamp of) a
/standN/attitude sample and none of the other stand's. Nothing is left in the root namespace.
"""
from conftest import executable, ROOT, spin_until
import pytest

# The whole module runs in the serial pass (test/conftest.py, docs/testing.md): its nodes run
# on the wall clock (the bridge's 100 ms fail-safes, real-time playback or discovery), and
# beside 3 other workers on 2 cores they failed in a clean-clone run (2026-12-20).
pytestmark = pytest.mark.serial


def _names(infos):
    return {f"{i.node_namespace.rstrip('/')}/{i.node_name}" for i in infos}


def test_two_namespaced_graphs_run_side_by_side(rclpy_node, start_process):
    from rclpy.parameter import parameter_value_to_python
    from rcl_interfaces.srv import GetParameters
    from rclpy.qos import qos_profile_sensor_data, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import Imu, JointState

    node = rclpy_node
    # Best effort as the publisher, but a deep queue: with sensor-data depth 5 a probe starved
    # for 100 ms on the loaded machine dropped samples the controller did get, and the
    # "every command answers one of its own stand's samples" count fell below 90 %.
    sensor_deep = QoSProfile(depth=200, reliability=ReliabilityPolicy.BEST_EFFORT)
    seen = {}
    for ns in ('stand1', 'stand2'):
        # Different initial attitudes: the two plants are two different stands.
        start_process(executable('quad_plant_sim', 'sim_graph'), '--mode', 'realtime',
                      '--variant', 'pid', '--params-file',
                      str(ROOT / 'config' / 'controller' / 'pid.yaml'), '--namespace', ns)
        seen[ns] = {'attitude': set(), 'esc': []}
        node.create_subscription(
            Imu, f'/{ns}/attitude',
            lambda m, ns=ns: seen[ns]['attitude'].add((m.header.stamp.sec,
                                                       m.header.stamp.nanosec)),
            sensor_deep)
        node.create_subscription(
            JointState, f'/{ns}/esc_command',
            lambda m, ns=ns: seen[ns]['esc'].append((m.header.stamp.sec,
                                                     m.header.stamp.nanosec)),
            QoSProfile(depth=50))
    root = []
    node.create_subscription(Imu, '/attitude', root.append, qos_profile_sensor_data)
    assert spin_until(node, lambda: all(len(seen[ns]['esc']) > 100 for ns in seen),
                      timeout=90.0), {ns: len(v['esc']) for ns, v in seen.items()}

    for ns, other in (('stand1', 'stand2'), ('stand2', 'stand1')):
        pubs = _names(node.get_publishers_info_by_topic(f'/{ns}/attitude'))
        subs = _names(node.get_subscriptions_info_by_topic(f'/{ns}/attitude'))
        assert pubs == {f'/{ns}/plant_sim'}, pubs
        assert f'/{ns}/attitude_controller' in subs and f'/{other}/attitude_controller' \
            not in subs, subs
        esc_pubs = _names(node.get_publishers_info_by_topic(f'/{ns}/esc_command'))
        assert esc_pubs == {f'/{ns}/attitude_controller'}, esc_pubs
        # Every command answers one of its own stand's samples, none of the other's.
        # (Counted from the probe's first attitude sample: the commands before it answer
        # samples sent before the probe's best-effort subscription was matched.)
        first = min(seen[ns]['attitude'])
        esc = [s for s in seen[ns]['esc'] if s >= first]
        answered = [s for s in esc if s in seen[ns]['attitude']]
        assert len(esc) > 50 and len(answered) >= 0.9 * len(esc), (len(answered), len(esc))
        assert not set(seen[ns]['esc']) & seen[other]['attitude']
        # The parameter file reached the namespaced controller (its keys were rewritten).
        client = node.create_client(GetParameters, f'/{ns}/attitude_controller/get_parameters')
        assert client.wait_for_service(timeout_sec=10.0)
        future = client.call_async(GetParameters.Request(names=['variant', 'roll.pid_kd']))
        assert spin_until(node, future.done, timeout=10.0)
        values = [parameter_value_to_python(v) for v in future.result().values]
        assert values == ['pid', 0.12], values
    assert not node.get_publishers_info_by_topic('/attitude') and not root
    assert not node.get_publishers_info_by_topic('/esc_command')


def _clock_nodes(node, topic, timeout=10.0):
    """
    Return the node names of `topic`'s publishers and subscribers, once every one is known.

    An endpoint can be discovered before its participant's node names arrive: rclpy then names
    it _NODE_NAMESPACE_UNKNOWN_/_NODE_NAME_UNKNOWN_ for a moment (a clean clone's serial pass,
    2026-12-21), so the probe waits for the names before it judges them.
    """
    def read():
        return (_names(node.get_publishers_info_by_topic(topic)),
                _names(node.get_subscriptions_info_by_topic(topic)))

    spin_until(node, lambda: not any('_UNKNOWN_' in n for n in set().union(*read())), timeout)
    return read()


def test_two_lockstep_graphs_each_run_on_their_own_clock(rclpy_node, start_process):
    """
    Issue 23 item 9: `--mode lockstep --namespace stand1` beside `--namespace stand2`.

    Each plant publishes its simulated time on /<ns>/clock and only its own graph's nodes read
    it (nothing on /clock): with one shared /clock, stand2's setpoint_player read stand1's time
    as often as its own and stamped stand2's schedule hundreds of simulated seconds ahead.
    stand1 runs alone first, so its time is far ahead of stand2's when stand2's player starts;
    the player's start (its log: "from t = X s", X = its clock + 10 s) must lie in stand2's own
    time, and stand2 must fly the scenario's step on its own timeline.
    """
    import re
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import Imu

    node = rclpy_node
    att = {'stand1': [], 'stand2': []}
    # Each graph's time now: its /<ns>/clock, keep last 1 (the attitude streams are backlogs:
    # in cc29's serial pass, load 0.6, the probe's newest stand2 sample was 92 s of stand2's time
    # behind the player's start, 135.6 against 33.8, and the check below failed on the probe)
    clock = {}
    for ns in att:
        node.create_subscription(
            Clock, f'/{ns}/clock',
            lambda m, ns=ns: clock.__setitem__(ns, m.clock.sec + m.clock.nanosec * 1e-9),
            QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT))
    for ns in att:
        node.create_subscription(
            Imu, f'/{ns}/attitude',
            lambda m, ns=ns: att[ns].append((m.header.stamp.sec + m.header.stamp.nanosec * 1e-9,
                                             m.orientation.x)),
            # stand2 deep: lockstep outruns this probe, and keep-last 1000 dropped the 4 s the
            # roll check reads (cc22); stand1 shallow: a deep backlog of stand1's 200 s ahead
            # kept the probe from stand2's newest sample (stand2_after 0.0).
            QoSProfile(depth=20000 if ns == 'stand2' else 1000,
                       reliability=ReliabilityPolicy.RELIABLE))
    graphs = {}

    def start(ns):
        graphs[ns] = start_process(
            executable('quad_plant_sim', 'sim_graph'), '--mode', 'lockstep', '--variant', 'pid',
            '--params-file', str(ROOT / 'config' / 'controller' / 'pid.yaml'),
            '--namespace', ns)

    start('stand1')
    assert spin_until(node, lambda: att['stand1'] and att['stand1'][-1][0] > 150.0,
                      timeout=120.0), (att['stand1'][-1:], graphs['stand1'].log()[-2000:])
    start('stand2')
    played = re.compile(r"playing scenario 'pulse' \(30 s\) from t = ([0-9.]+) s")
    assert spin_until(node, lambda: played.search(graphs['stand2'].log()), timeout=90.0), \
        graphs['stand2'].log()[-3000:]
    stand1_then = clock.get('stand1', 0.0)
    spin_until(node, lambda: False, 0.5)
    stand2_after = clock.get('stand2', 0.0)
    t_start = float(played.search(graphs['stand2'].log()).group(1))

    for ns, other in (('stand1', 'stand2'), ('stand2', 'stand1')):
        pubs, subs = _clock_nodes(node, f'/{ns}/clock')
        assert pubs == {f'/{ns}/plant_sim'}, pubs
        assert {f'/{ns}/attitude_controller', f'/{ns}/setpoint_player'} <= subs, subs
        assert not any(n.startswith(f'/{other}/') for n in subs), subs
    pubs, subs = _clock_nodes(node, '/clock')
    assert not pubs and not subs, (pubs, subs)
    # X - 10 s is the player's clock when it started: a time stand2 had reached by then
    # (stand2's clock half a second later is at or past it), not stand1's.
    assert t_start - 10.0 <= stand2_after, (t_start, stand2_after, stand1_then)
    # The pulse steps roll to 15 deg 2 s after the start: stand2 flies it on its own timeline.
    assert spin_until(node, lambda: att['stand2'][-1][0] > t_start + 6.0, timeout=120.0)
    rolled = [2.0 * x for t, x in att['stand2'] if t_start + 2.0 < t < t_start + 6.0]
    assert rolled and max(rolled) > 0.17, (t_start, max(rolled, default=None))   # > 10 deg
