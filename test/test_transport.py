"""
The project's DDS transport: UDP on 127.0.0.1 only, no Fast DDS shared memory (issue 23, item 12).

A process SIGKILLed while it writes to a reader's Fast DDS shared-memory port leaves the port
locked, and every other writer to that reader blocks ~1 s on it (the controller's stop after a
plant kill included; test_controller_safety.py). scripts/env.sh (and conftest.py, demo_run, hil,
the benchmarks through ros_domain.loopback_transport) therefore run every process with
ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT and config/fastdds/loopback_udp.xml; under the
LOCALHOST range rmw_fastrtps adds a shared-memory transport itself. Checked here on real
processes: no fastrtps segment mapped or open, every UDP socket bound to 127.0.0.1, separate
processes discover each other, and another ROS_DOMAIN_ID does not see them. And env.sh keeps a
range or profile the user set, saying so.
"""
import os
from pathlib import Path
import subprocess

from conftest import ROOT, spin_until

PROFILE = ROOT / 'config' / 'fastdds' / 'loopback_udp.xml'


def _shm_files(pid):
    """Return the fastrtps shared-memory files process `pid` maps or holds open."""
    mapped = {line.split()[-1] for line in Path(f'/proc/{pid}/maps').read_text().splitlines()
              if '/dev/shm/' in line}
    held = set()
    for fd in Path(f'/proc/{pid}/fd').iterdir():
        try:
            held.add(os.readlink(fd))
        except OSError:
            pass
    return sorted(f for f in mapped | held if f.startswith('/dev/shm/fastrtps'))


def _udp_addresses(pid):
    """Return the local addresses ('a.b.c.d', or 'v6:...') of the UDP sockets of `pid`."""
    inodes = set()
    for fd in Path(f'/proc/{pid}/fd').iterdir():
        try:
            link = os.readlink(fd)
        except OSError:
            continue
        if link.startswith('socket:['):
            inodes.add(link[8:-1])
    found = []
    for table in ('udp', 'udp6'):
        for line in Path(f'/proc/{pid}/net/{table}').read_text().splitlines()[1:]:
            fields = line.split()
            if fields[9] not in inodes:
                continue
            address = fields[1].split(':')[0]
            if table == 'udp':
                found.append('.'.join(str(int(address[i:i + 2], 16)) for i in (6, 4, 2, 0)))
            else:
                found.append('v6:' + address)
    return found


def test_the_nodes_use_loopback_udp_without_shared_memory(start_node, rclpy_node):
    controller = start_node('quad_attitude_control', 'controller', '--ros-args',
                            '-p', "gains_search_path:=''")
    plant = start_node('quad_plant_sim', 'plant_sim', '--ros-args', '--params-file',
                       str(ROOT / 'config' / 'plant_sim.yaml'), '-p', 'mode:=realtime')
    from sensor_msgs.msg import JointState
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    answers = []
    rclpy_node.create_subscription(JointState, '/controller/state', answers.append,
                                   QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE))
    # Discovery and data between three processes: the plant's /attitude reaches the controller,
    # whose answers reach this one.
    assert spin_until(rclpy_node, lambda: len(answers) > 25, 30.0), (
        controller.log()[-2000:], plant.log()[-2000:])
    for pid in (controller.proc.pid, plant.proc.pid, os.getpid()):
        assert _shm_files(pid) == [], (pid, os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE'))
        addresses = _udp_addresses(pid)
        assert addresses and set(addresses) == {'127.0.0.1'}, (pid, addresses)


def test_another_domain_does_not_see_the_nodes(start_node, rclpy_node):
    from quad_attitude_control.ros_domain import private_domain
    other = private_domain(20, 80)
    assert other != os.environ['ROS_DOMAIN_ID']
    start_node('quad_attitude_control', 'controller', '--ros-args', '-p',
               "gains_search_path:=''", env=dict(os.environ, ROS_DOMAIN_ID=other))
    assert not spin_until(rclpy_node, lambda: rclpy_node.count_publishers('/esc_command'), 5.0)
    start_node('quad_attitude_control', 'controller', '--ros-args', '-p',
               "gains_search_path:=''")
    assert spin_until(rclpy_node, lambda: rclpy_node.count_publishers('/esc_command') == 1, 15.0)
    spin_until(rclpy_node, lambda: False, 1.0)
    assert rclpy_node.count_publishers('/esc_command') == 1


def _env_sh(**env):
    keep = {k: v for k, v in os.environ.items()
            if k not in ('ROS_AUTOMATIC_DISCOVERY_RANGE', 'FASTRTPS_DEFAULT_PROFILES_FILE')}
    out = subprocess.run(
        ['bash', '-c', f'source {ROOT}/scripts/env.sh && echo "$ROS_AUTOMATIC_DISCOVERY_RANGE"'
         ' && echo "${FASTRTPS_DEFAULT_PROFILES_FILE:-}"'],
        env=dict(keep, **env), capture_output=True, text=True, check=True)
    return out.stdout.split('\n')[:2], out.stderr


def test_env_sh_sets_the_loopback_profile_and_keeps_a_users_own():
    assert _env_sh() == (['SYSTEM_DEFAULT', str(PROFILE)], '')
    assert _env_sh(ROS_AUTOMATIC_DISCOVERY_RANGE='SYSTEM_DEFAULT',
                   FASTRTPS_DEFAULT_PROFILES_FILE=str(PROFILE)) == (
        ['SYSTEM_DEFAULT', str(PROFILE)], '')          # sourced twice: no note
    values, note = _env_sh(ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
    assert values == ['LOCALHOST', ''] and 'not in use' in note, (values, note)
    values, note = _env_sh(FASTRTPS_DEFAULT_PROFILES_FILE='/tmp/mine.xml')
    assert values == ['', '/tmp/mine.xml'] and 'not in use' in note, (values, note)


def test_loopback_transport_keeps_a_callers_choice_unless_forced():
    from quad_attitude_control.ros_domain import loopback_transport
    env = {}
    assert loopback_transport(env) == str(PROFILE)
    assert env == {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SYSTEM_DEFAULT',
                   'FASTRTPS_DEFAULT_PROFILES_FILE': str(PROFILE)}
    env = {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}
    loopback_transport(env)
    assert env == {'ROS_AUTOMATIC_DISCOVERY_RANGE': 'SUBNET'}
    loopback_transport(env, force=True)
    assert env['ROS_AUTOMATIC_DISCOVERY_RANGE'] == 'SYSTEM_DEFAULT'
