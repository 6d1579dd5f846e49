"""
Logging and live view (DESIGN §8c, §10): what watching and keeping a 50 Hz flight costs.

live view: plant_sim (real time, 50 Hz), the controller (config/controller/pid.yaml), the setpoint
player (pulse) and `live_view` run as processes on a private ROS domain; a plain WebSocket
client (test/foxglove_client.py) in this process subscribes to every channel, and a plain rclpy
probe process subscribes to /attitude directly. Per /attitude sample (plant_sim stamps it with
the wall time when it publishes it):
- live_view_added_latency_ms: (client receipt - stamp) - (probe receipt - stamp), p99 over the
  samples both got: what the view adds on top of one DDS hop (p50 printed beside it);
- live_view_forward_latency_ms: client receipt - the view's own receipt (the log time it puts
  on each message), p99: the view's processing and the WebSocket hop alone;
- live_view_cpu_pct: the live_view process's CPU time / wall time while the client is subscribed
  to everything [% of one core];
- live_view_rate_hz: /attitude messages per second the client received.
bag recorder: test/counting_publisher.py (plain rclpy) publishes N messages at 50 Hz on 3 topics
(best-effort Imu, reliable JointState as padded bytes, transient-local String) and
`ros2 bag record` (ros2cli_lite) records them:
- bag_record_cpu_pct: the recorder's CPU time / wall time over the publishing [% of one core];
- bag_record_lost: messages published - messages in the bag (all 3 topics).
Every figure is printed with the load average and the steal over its measurement, the live
view's also with the time its threads waited, runnable, for a CPU (/proc/<pid>/task/*/schedstat):
on a shared machine that wait, not the view's work, makes the latency tail.
"""
import os
from pathlib import Path
import signal
import socket
import statistics
import subprocess
import sys
import tempfile
import time

from benchlib import emit, figure, parse_args, StealMeter, stop_process_groups
from quad_attitude_control.ros_domain import loopback_transport
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / 'test'))
from foxglove_client import FoxgloveClient  # noqa: E402

INSTALL = ROOT / 'install'
PLANT = [str(INSTALL / 'quad_plant_sim' / 'lib' / 'quad_plant_sim' / 'plant_sim'),
         '--ros-args', '--params-file', str(ROOT / 'config' / 'plant_sim.yaml'),
         '-p', 'mode:=realtime']
CONTROLLER = [str(INSTALL / 'quad_attitude_control' / 'lib' / 'quad_attitude_control' /
                  'controller'), '--ros-args', '--params-file',
              str(ROOT / 'config' / 'controller' / 'pid.yaml')]
PLAYER = [str(INSTALL / 'quad_scenarios' / 'lib' / 'quad_scenarios' / 'setpoint_player'),
          '--ros-args', '-p', 'scenario:=pulse']
LIVE_VIEW = str(INSTALL / 'quad_logging' / 'lib' / 'quad_logging' / 'live_view')
PUBLISHER = str(ROOT / 'test' / 'counting_publisher.py')
CLK_TCK = os.sysconf('SC_CLK_TCK')

_PROBE = r'''
import json, sys, time
import rclpy
from rclpy.qos import qos_profile_sensor_data
from sensor_msgs.msg import Imu
from quad_attitude_control.wire import read_stamp
rclpy.init()
node = rclpy.create_node('latency_probe')
seen = {}
def on(data):
    now = time.time_ns()
    sec, nsec = read_stamp(data)
    seen[sec * 1_000_000_000 + nsec] = now
node.create_subscription(Imu, '/attitude', on, qos_profile_sensor_data, raw=True)
end = time.monotonic() + float(sys.argv[1])
while time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.05)
print(json.dumps(seen))
'''


class Processes:
    """Processes on one private ROS domain, stopped together (process groups)."""

    def __init__(self, domain):
        """Remember the environment every process gets."""
        self.env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
        loopback_transport(self.env, force=True)
        self.procs = []

    def start(self, argv, stdout=subprocess.DEVNULL):
        """Start one process; return its Popen."""
        proc = subprocess.Popen(argv, env=self.env, stdout=stdout, stderr=subprocess.DEVNULL,
                                start_new_session=True, text=True)
        self.procs.append(proc)
        return proc

    def stop(self):
        """SIGINT every process group, SIGKILL what is left after 5 s."""
        stop_process_groups(self.procs)
        self.procs = []


def cpu_s(pid):
    """Return the CPU time [s] (user + system) process `pid` has used."""
    fields = Path(f'/proc/{pid}/stat').read_text().rsplit(')', 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / CLK_TCK


def runqueue_wait_s(pid):
    """Return the time [s] the threads of `pid` waited, runnable, for a CPU (schedstat)."""
    total = 0
    for task in Path(f'/proc/{pid}/task').iterdir():
        try:
            total += int((task / 'schedstat').read_text().split()[1])
        except (OSError, IndexError, ValueError):
            continue
    return total * 1e-9


def free_port():
    """Return a free TCP port on the loopback."""
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def loadavg():
    """Return the 1-minute load average."""
    return float(Path('/proc/loadavg').read_text().split()[0])


def p99(values):
    """Return the 99th percentile (nearest rank) of `values`."""
    ordered = sorted(values)
    return ordered[min(len(ordered) - 1, round(0.99 * (len(ordered) - 1)))]


def live_view(seconds, domain):
    """Measure the live view on the real-time graph; return its figures and a summary line."""
    from quad_attitude_control.wire import read_stamp
    procs = Processes(domain)
    port = free_port()
    try:
        for argv in (PLANT, CONTROLLER, PLAYER):
            procs.start(argv)
        view = procs.start([LIVE_VIEW, '--ros-args', '-p', f'port:={port}'])
        client = FoxgloveClient(f'ws://127.0.0.1:{port}')
        wanted = {'/attitude', '/esc_command', '/controller/state', '/live_view/tf'}
        if not client.pump(60, until=lambda: wanted <= set(client.topics())):
            raise RuntimeError(f'live_view did not advertise {sorted(wanted)} within 60 s')
        # foxglove-sdk 0.30.3 may refuse a subscribe sent right after the channel's advertise
        client.pump(1.0)
        client.subscribe(None)
        client.pump(3.0)                                  # warm-up: every channel flowing
        client.subscribe(None)                            # channels advertised meanwhile
        probe = procs.start([sys.executable, '-c', _PROBE, str(seconds + 4.0)],
                            stdout=subprocess.PIPE)
        client.pump(3.0)                                  # the probe discovers the plant
        client.messages.clear()
        load0 = loadavg()
        with StealMeter() as steal:
            cpu0, wait0, wall0 = cpu_s(view.pid), runqueue_wait_s(view.pid), time.monotonic()
            client.pump(seconds)
            cpu1, wait1, wall1 = cpu_s(view.pid), runqueue_wait_s(view.pid), time.monotonic()
        out, _ = probe.communicate(timeout=30)
    finally:
        procs.stop()
    import json
    direct = {int(k): v for k, v in json.loads(out).items()}
    via_view = {}
    forward = []
    for _, logged, received, payload in (m for m in client.messages if m[0] == '/attitude'):
        sec, nsec = read_stamp(payload)
        via_view.setdefault(sec * 1_000_000_000 + nsec, received)
        forward.append((received - logged) * 1e-6)
    client.close()
    both = sorted(set(direct) & set(via_view))
    if len(both) < 0.5 * len(via_view) or not both:
        raise RuntimeError(f'the probe got {len(direct)} samples, the client {len(via_view)}, '
                           f'{len(both)} in common')
    added = [(via_view[s] - direct[s]) * 1e-6 for s in both]
    absolute = [(via_view[s] - s) * 1e-6 for s in via_view]
    rate = (len(via_view) - 1) / ((max(via_view) - min(via_view)) * 1e-9)
    cpu_pct = 100.0 * (cpu1 - cpu0) / (wall1 - wall0)
    figs = {
        'live_view_added_latency_ms': figure(p99(added), 'ms', '<= 5 (p99)', len(added)),
        'live_view_forward_latency_ms': figure(p99(forward), 'ms', '(p99)', len(forward)),
        'live_view_cpu_pct': figure(cpu_pct, '% of a core', '<= 5', 1),
        'live_view_rate_hz': figure(rate, 'Hz', '50', len(via_view)),
    }
    note = (f'live view over {seconds:.0f} s: added latency p50 '
            f'{statistics.median(added):.3f} ms p99 {p99(added):.3f} ms ({len(added)} samples),'
            f' view -> client p99 {p99(forward):.3f} ms, publish -> client p99'
            f' {p99(absolute):.3f} ms, {len(client.messages)} messages on'
            f' {len(client.subscriptions)} channels; live_view waited for a CPU'
            f' {1e3 * (wait1 - wait0) / (wall1 - wall0):.1f} ms/s; load {load0:.2f},'
            f' {steal.label()}')
    return figs, note


def bag_record(count, domain):
    """Record `count` x 3 messages at 50 Hz; return the recorder's figures and a summary."""
    procs = Processes(domain)
    with tempfile.TemporaryDirectory() as tmp:
        bag = Path(tmp) / 'bench'
        log = Path(tmp) / 'publisher.log'
        try:
            with open(log, 'w') as f:
                pub = procs.start([sys.executable, PUBLISHER, '--count', str(count),
                                   '--rate', '50', '--delay', '1.0', '--wait-subscribers'],
                                  stdout=f)
            recorder = procs.start([sys.executable, '-m', 'ros2cli_lite', 'bag', 'record',
                                    '-o', str(bag), '/plain/imu', '/plain/joints',
                                    '/plain/text'])
            deadline = time.monotonic() + 60
            while 'subscribed' not in log.read_text():
                if time.monotonic() > deadline or pub.poll() is not None:
                    raise RuntimeError('the recorder did not subscribe within 60 s')
                time.sleep(0.05)
            time.sleep(1.0)                           # the publisher's --delay
            load0 = loadavg()
            with StealMeter() as steal:
                cpu0, wall0 = cpu_s(recorder.pid), time.monotonic()
                while 'published' not in log.read_text():
                    if time.monotonic() > deadline + count / 50.0:
                        raise RuntimeError('the publisher did not finish')
                    time.sleep(0.05)
                cpu1, wall1 = cpu_s(recorder.pid), time.monotonic()
            time.sleep(1.0)                           # the last reliable samples
            os.killpg(recorder.pid, signal.SIGINT)
            recorder.wait(timeout=30)
        finally:
            procs.stop()
        meta = yaml.safe_load((bag / 'metadata.yaml').read_text())
        recorded = meta['rosbag2_bagfile_information']['message_count']
    lost = 3 * count - recorded
    cpu_pct = 100.0 * (cpu1 - cpu0) / (wall1 - wall0)
    figs = {
        'bag_record_cpu_pct': figure(cpu_pct, '% of a core', 'little (3 topics at 50 Hz)', 1),
        'bag_record_lost': figure(lost, 'messages', '0', 3 * count),
    }
    note = (f'ros2 bag record, 3 topics x {count} at 50 Hz: {recorded} of {3 * count} recorded,'
            f' CPU {cpu_pct:.2f} % of a core; load {load0:.2f}, {steal.label()}')
    return figs, note


def main():
    """Run both measurements, print and save the figures."""
    args = parse_args(__doc__.splitlines()[1])
    domain = 150 + os.getpid() % 60
    seconds, count = (10.0, 500) if args.quick else (30.0, 1500)
    figs, notes = {}, []
    for measure, arg in ((live_view, seconds), (bag_record, count)):
        part, note = measure(arg, domain)
        figs.update(part)
        notes.append(note)
        print(note, flush=True)
    emit(figs, args.out)


if __name__ == '__main__':
    main()
