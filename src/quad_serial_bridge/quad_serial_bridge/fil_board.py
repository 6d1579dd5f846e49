"""
Firmware in the loop: the compiled quad_stand.elf in simavr flies the stand model over a pty.

`fil_board --link /tmp/quad_stand` builds (once, cached) the firmware and the simavr harness
(firmware/simavr_stand/simavr_stand.c, `--live`), opens a pty as virtual_arduino does and runs
the ATmega328P at 16 MHz in lockstep with quad_plant_sim's stand model, one plant sub-step
(1 ms) at a time:
- the firmware's UART is the pty: bytes serial_bridge writes go onto the board's RX line at
  115200 baud, the bytes the firmware writes come out on it (HELLO, telemetry, STATUS);
- its I2C bus has the harness's MPU6050 at 0x68, whose output registers are set at the sensor's
  sample rate (200 Hz: SMPLRT_DIV 4 as the firmware configures it) from the stand's sensor
  model (Stand.measure: noise, bias, delay): the accelerometer reads gravity at the measured
  roll and pitch (8192 LSB/g), the gyro the body rates of the measured Euler rates (ZYX,
  65.5 LSB per deg/s), both rounded to int16 as the sensor's ADC does;
- the pulses traced on D4..D7 (the width of the last complete pulse of each) drive the motors.
A SIM_RESET frame (the graph's /serial_bridge/reset) is also passed on to the firmware, which
ignores its TYPE; here it puts the stand back at rest, as virtual_arduino does.

Time: by default the loop is paced to the wall clock (real time) when it is fast enough; it
cannot go faster than simavr and this process manage, so on a loaded machine it runs behind
(0.4x real time at load 13 on this 2-core machine). With --clock it does not pace and
publishes its simulated time on /clock (every 2 ms) instead: serial_bridge and the controller
then run with use_sim_time, so the whole loop runs on the board's simulated time, as fast as
simavr goes (the link's wall-clock delays then count at the real-time factor). With --clock the
loop is also in lockstep with the controller, as plant_sim's lockstep is: while the firmware
is armed, after each telemetry frame it goes out the simulation holds what the bridge writes
and waits at --link-delay (4 ms of simulated time by default: the PC's turnaround, counted
from the frame's last byte; the frame's 2.9 ms and the command's 1.5 ms on the wire are the
UART's own, so a frame's answer reaches the firmware ~8.4 ms after the frame began, and acts
on the stand with the next 400 Hz pulse, ~11 ms after it: quad_experiments.fil_causes)
until the command that answers that frame has arrived, then
hands the held frames to the firmware at once (of several COMMAND frames only the last: the
bridge's re-sends of the previous command are superseded). The answer is recognised by its
pulse widths: this process reads the controller's /esc_command answers (a non-zero stamp) and
waits for a COMMAND frame carrying the first answer that came after the frame went out (clamped
to the bridge's default 1000-2000 us). Waiting for any COMMAND frame was not enough: the
bridge's tick thread re-sends the last command after 22 ms of wall time without
/esc_command (link.RESEND_S), so on a loaded machine the re-send released the simulation and
the answer landed some simulated time later, by as much as the machine was slow (a 4 s PID
episode cost 5.5 deg s instead of 2.3). A starved process delays the loop and never the
command; after 2 s of wall time without the answer the loop goes on and logs `lockstep_timeout`
(the runner rejects such an episode). Every second it
logs the real-time factor (simulated / wall time over the last second) to --events, and at the
end the factor of the whole run.

Events (--events, JSON lines, time.monotonic() stamps): `hello`, `outputs` when the firmware's
telemetry says armed changed (armed false: a watchdog trip or a stop), `reset` (MCU reset),
`speed` (real-time factor), `lockstep_timeout` (--clock: no answer within 2 s of wall time),
as virtual_arduino writes them where they mean the same.
"""
import argparse
import json
import math
import os
import select
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

from quad_attitude_control import interface as itf

from . import protocol as P
from .simavr_stand import build_firmware, build_harness, F_CPU_HZ, FIRMWARE_DIR, HARNESS_SOURCE
from .stand import StandAdapter
from .virtual_arduino import plant_values, PtyPort

ACC_LSB_PER_G = 8192.0              # +-4 g (ACCEL_CONFIG 0x08, as the firmware sets it)
GYRO_LSB_PER_DEG_S = 65.5           # +-500 deg/s (GYRO_CONFIG 0x08)
MPU_PERIOD_S = 0.005                # 200 Hz sample rate (1 kHz / (1 + SMPLRT_DIV 4))
CLOCK_PERIOD_S = 0.002              # --clock: /clock every 2 ms of simulated time
STOP_US = 1000.0
ESC_RANGE_US = (1000.0, 2000.0)     # the bridge's default esc_min_us, esc_max_us (its clamp)
LOCKSTEP_TIMEOUT_S = 2.0            # wall time the loop waits for an answer, at most


def _lsb(x):
    return max(-32768, min(32767, int(round(x))))


def mpu_registers(att, rates):
    """
    Return the MPU6050's six outputs [LSB] (ax, ay, az, gx, gy, gz) of a measured state.

    att: (roll, pitch, yaw) [rad]; rates: the Euler rates [rad/s] (the stand model's rates).
    The gyro measures body rates: p = roll' - sin(pitch) yaw', q = cos(roll) pitch' +
    sin(roll) cos(pitch) yaw', r = -sin(roll) pitch' + cos(roll) cos(pitch) yaw', the inverse
    of the transform the firmware applies; the accelerometer sees gravity only (a stand pivots
    about its centre: no linear acceleration).
    """
    roll, pitch = att[0], att[1]
    sr, cr, sp, cp = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
    acc = (-sp, sr * cp, cr * cp)
    body = itf.euler_to_body_rates(roll, pitch, *rates)
    k = math.degrees(1.0) * GYRO_LSB_PER_DEG_S
    return tuple(_lsb(a * ACC_LSB_PER_G) for a in acc) + tuple(_lsb(w * k) for w in body)


def _stale(target, sources):
    return not target.exists() or any(s.stat().st_mtime > target.stat().st_mtime
                                      for s in sources)


def build(build_dir):
    """Build the firmware and the harness into `build_dir` when stale; return (harness, elf)."""
    build_dir = Path(build_dir)
    build_dir.mkdir(parents=True, exist_ok=True)
    elf = build_dir / 'fw' / 'quad_stand.elf'
    if _stale(elf, list(FIRMWARE_DIR.iterdir())):
        elf = build_firmware(build_dir / 'fw')
    harness = build_dir / 'simavr_stand'
    if _stale(harness, [HARNESS_SOURCE]):
        harness = build_harness(build_dir)
    return harness, elf


class Firmware:
    """The harness process in --live mode: write MPU outputs and RX bytes, run cycles."""

    def __init__(self, harness, elf):
        """Start the simulated board (power-up)."""
        self.proc = subprocess.Popen([str(harness), str(elf), '0', '--live'],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True,
                                     bufsize=1)
        self.widths = [STOP_US] * 4     # the last complete pulse on D4..D7 [us]
        self.cycle = 0
        self.resets = 0

    def step(self, cycles, mpu=None, rx=b''):
        """Run `cycles` CPU cycles; return the bytes the firmware wrote meanwhile."""
        cmd = ''
        if mpu is not None:
            cmd += 'M ' + ' '.join(str(v) for v in mpu) + '\n'
        if rx:
            cmd += 'W ' + rx.hex() + '\n'
        self.proc.stdin.write(cmd + f'S {int(cycles)}\n')
        self.proc.stdin.flush()
        out = bytearray()
        while True:
            line = self.proc.stdout.readline()
            if not line:
                raise RuntimeError(f'simavr_stand ended ({self.proc.wait()}).')
            tag = line[0]
            if tag == 'K':
                self.cycle = int(line.split()[1])
                return bytes(out)
            if tag == 'U':
                out.append(int(line.split()[2], 16))
            elif tag == 'E':
                _, pin, rise, fall = line.split()
                self.widths[int(pin)] = (int(fall) - int(rise)) * 1e6 / F_CPU_HZ
            elif tag == 'R' and int(line.split()[1]) > 0:
                self.resets += 1
                self.widths = [STOP_US] * 4
            elif tag == 'Z':
                raise RuntimeError(f'simavr_stand stopped: {line.strip()}')

    def close(self):
        """End the harness."""
        if self.proc.poll() is None:
            self.proc.stdin.close()
            try:
                self.proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()


class Answers:
    """The controller's /esc_command answers by stamp, as the lockstep looks them up."""

    def __init__(self):
        """No answer yet."""
        self.lock = threading.Lock()
        self.values = {}        # stamp [ns] -> the pulse widths the bridge sends for it [us]

    def add(self, stamp_ns, esc_us):
        """Record the answer to the sample `stamp_ns` (esc1..esc4 [us]) as the bridge clamps it."""
        low, high = ESC_RANGE_US
        with self.lock:
            self.values[stamp_ns] = tuple(min(max(u, low), high) for u in esc_us)
            while len(self.values) > 256:
                self.values.pop(next(iter(self.values)))

    def to(self, stamp_ns):
        """Return the pulse widths answering the sample `stamp_ns`, or None (not yet)."""
        with self.lock:
            return self.values.get(stamp_ns)


def _carries(command, esc_us):
    """Return whether a COMMAND frame's whole-us widths are the answer's (rounding apart)."""
    return all(abs(a - b) <= 0.5 + 1e-9 for a, b in zip(command.esc_us, esc_us))


class FilBoard:
    """The lockstep loop: pty <-> firmware <-> stand model."""

    def __init__(self, port, stand, firmware, events=None, realtime=True, clock=None,
                 link_delay_s=0.004, answers=None):
        """
        Wire the pty, the stand and the firmware; clock(sim_s) publishes simulated time.

        answers: the controller's /esc_command answers (`Answers`) for the lockstep (--clock).
        """
        self.port, self.stand, self.fw = port, stand, firmware
        self.events = events
        self.realtime = realtime and clock is None
        self.clock = clock
        self.clock_every = max(1, int(round(CLOCK_PERIOD_S / stand.substep_s)))
        self.h = stand.substep_s
        self.cycles = int(round(self.h * F_CPU_HZ))
        self.mpu_every = max(1, int(round(MPU_PERIOD_S / self.h)))
        self.rx_parser, self.tx_parser = P.Parser(), P.Parser()
        self.armed = False
        self.sim_s = 0.0
        self.link_delay_s = link_delay_s
        self.awaiting = None        # lockstep: simulated time of a telemetry frame not answered
        self.answers = answers
        self.answered = 0           # the stamp [ns] of the awaited frame (its t_us, unwrapped)
        self.board_clock = P.BoardClock()   # the stamps serial_bridge gives on simulated time
        self.held = []              # lockstep: frames from the host not yet given to the firmware
        self.pending_rx = b''
        self.waits_s = []           # wall time the loop waited for a command, per frame
        self.timeouts = 0

    def log(self, event, **fields):
        """Append one JSON event line (monotonic time)."""
        if self.events:
            fields.update(t=time.monotonic(), event=event)
            self.events.write(json.dumps(fields) + '\n')
            self.events.flush()

    def _from_host(self, data):
        """Parse the host's bytes; return those to give the firmware now (lockstep: held)."""
        frames = self.rx_parser.feed(data)
        for frame in frames:
            if frame.type == P.TYPE_SIM_RESET and not frame.payload:
                self.stand.reset()
                self.log('sim_reset')
        if self.answers is None:
            if any(f.type == P.TYPE_COMMAND for f in frames):
                self.awaiting = None
            return data
        self.held += frames
        return b'' if self.awaiting is not None else self._release()

    def _answered(self):
        """Lockstep: return whether the held frames carry the awaited answer (or a disarm)."""
        esc = self.answers.to(self.answered)
        for frame in self.held:
            if frame.type == P.TYPE_COMMAND:
                cmd = P.decode(frame)
                if cmd is not None and (not cmd.arm or (esc is not None and _carries(cmd, esc))):
                    return True
        return False

    def _release(self):
        """Return the held frames as bytes, a COMMAND frame only where no later one follows."""
        last = max((i for i, f in enumerate(self.held) if f.type == P.TYPE_COMMAND), default=-1)
        out = b''.join(P.encode_frame(f.type, f.seq, f.payload) for i, f in enumerate(self.held)
                       if f.type != P.TYPE_COMMAND or i == last)
        self.held = []
        return out

    def _from_board(self, data):
        for frame in self.tx_parser.feed(data):
            msg = P.decode(frame)
            if isinstance(msg, P.Hello):
                self.log('hello', fw=[msg.fw_major, msg.fw_minor])
            elif isinstance(msg, P.Telemetry):
                stamp_ns = self.board_clock.stamp_ns(msg.t_us)
                armed = bool(msg.flags & P.FLAG_ARMED)
                if armed and self.clock is not None and self.awaiting is None:
                    self.awaiting = self.sim_s
                    if self.answers is not None:
                        self.answered = stamp_ns
                if armed != self.armed:
                    self.armed = armed
                    self.log('outputs', armed=armed, esc_us=list(msg.esc_us), sim_t=self.sim_s)

    def _await_command(self, timeout_s=LOCKSTEP_TIMEOUT_S):
        """Lockstep: read the pty until the answer arrived (or `timeout_s` of wall time)."""
        start = time.monotonic()

        def done():
            return self.awaiting is None if self.answers is None else self._answered()
        while not done() and time.monotonic() - start < timeout_s:
            select.select([self.port.master], [], [], 0.005)
            data = self.port.read()
            if data:
                self.pending_rx += self._from_host(data)
        if not done():
            self.timeouts += 1
            self.log('lockstep_timeout', sim_t=self.sim_s, timeout_s=timeout_s)
        self.waits_s.append(time.monotonic() - start)
        self.awaiting = None
        if self.answers is not None:
            self.pending_rx += self._release()

    def run(self, duration_s=math.inf):
        """Run until interrupted (or `duration_s` of simulated time); return the RT factor."""
        self.port.open()
        print(f'fil_board: serial port {self.port.path}'
              + (f' (link {self.port.link})' if self.port.link else ''), flush=True)
        self.start = time.monotonic()
        try:
            self._loop(duration_s)
        finally:
            factor = self.sim_s / max(1e-9, time.monotonic() - self.start)
            self.log('speed', realtime_factor_run=factor, sim_t=self.sim_s)
        return factor

    def _loop(self, duration_s):
        start = last = self.start
        last_sim, k = 0.0, 0
        while self.sim_s < duration_s:
            if self.awaiting is not None and self.sim_s >= self.awaiting + self.link_delay_s:
                self._await_command()
            new = self.port.read()
            if new:
                new = self._from_host(new)
            rx, self.pending_rx = self.pending_rx + new, b''
            mpu = None
            if k % self.mpu_every == 0:
                mpu = mpu_registers(*self.stand.measure())
            out = self.fw.step(self.cycles, mpu, rx)
            if out:
                self.port.write(out)
                self._from_board(out)
            self.stand.advance(list(self.fw.widths), 1)
            k += 1
            self.sim_s = k * self.h
            if self.clock is not None and k % self.clock_every == 0:
                self.clock(self.sim_s)
            now = time.monotonic()
            if self.realtime:
                ahead = start + self.sim_s - now
                if ahead > 0:
                    select.select([self.port.master], [], [], ahead)
                    now = time.monotonic()
            if now - last >= 1.0:
                self.log('speed', realtime_factor=(self.sim_s - last_sim) / (now - last),
                         sim_t=self.sim_s, resets=self.fw.resets)
                last, last_sim = now, self.sim_s


def parse_args(argv):
    """Return the parsed command line."""
    ap = argparse.ArgumentParser(prog='fil_board', description=__doc__.split('\n')[1])
    ap.add_argument('--link', help='symlink path to the serial port (e.g. /tmp/quad_stand)')
    ap.add_argument('--events', help='JSON-lines event log path')
    ap.add_argument('--plant-params', metavar='FILE',
                    help='plant_sim parameter file (e.g. config/plant_sim.yaml)')
    ap.add_argument('--plant', action='append', default=[], metavar='KEY=VALUE',
                    help='plant parameter override, e.g. sensor.seed=1000 (repeatable)')
    ap.add_argument('--build-dir', type=Path,
                    default=Path(os.environ.get('XDG_CACHE_HOME', Path.home() / '.cache'))
                    / 'quad_fil', help='where the firmware and the harness are built')
    ap.add_argument('--duration', type=float, default=math.inf,
                    help='stop after S seconds of simulated time (default: until Ctrl-C)')
    ap.add_argument('--free-run', action='store_true',
                    help='do not pace to the wall clock (as fast as simavr runs)')
    ap.add_argument('--link-delay', type=float, default=0.004, metavar='S',
                    help='--clock: simulated time from the last byte of a telemetry frame to '
                    'its command going onto the wire (the PC\'s turnaround)')
    ap.add_argument('--clock', action='store_true',
                    help='publish the simulated time on /clock (implies --free-run); run the '
                    'bridge and the controller with use_sim_time:=true')
    args, _ros = ap.parse_known_args(argv)
    try:
        args.plant_values = plant_values(args.plant_params, args.plant)
    except (OSError, ValueError) as exc:
        ap.error(str(exc))
    return args


def main(argv=None):
    """Build, then fly the firmware until Ctrl-C."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if not shutil.which('avr-gcc'):
        print('fil_board: avr-gcc is missing (scripts/apt-packages.txt).', file=sys.stderr)
        return 2
    harness, elf = build(args.build_dir)
    events = open(args.events, 'a') if args.events else None
    fw = Firmware(harness, elf)
    clock, answers, node = (None, None, None) if not args.clock else _ros_side()
    board = FilBoard(PtyPort(args.link), StandAdapter(args.plant_values), fw, events,
                     realtime=not args.free_run, clock=clock, link_delay_s=args.link_delay,
                     answers=answers)
    try:
        factor = board.run(args.duration)
        print(f'fil_board: real-time factor {factor:.2f}', flush=True)
    except KeyboardInterrupt:
        pass
    finally:
        fw.close()
        board.port.close()
        if events:
            events.close()
        if node is not None:
            import rclpy
            node.destroy_node()
            rclpy.try_shutdown()
    return 0


def _ros_side():
    """
    Return (publish(sim_s), answers, node): /clock and the controller's answers.

    /clock as plant_sim offers it (reliable, keep last 1); the /esc_command answers
    (`Answers`) are read in a thread of their own.
    """
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import JointState
    from quad_attitude_control.command_check import by_name
    rclpy.init()
    node = rclpy.create_node('fil_board_clock')
    pub = node.create_publisher(Clock, '/clock', QoSProfile(
        depth=1, reliability=ReliabilityPolicy.RELIABLE))
    answers = Answers()

    def on_esc(msg):
        esc, problem = by_name(msg.name, msg.effort)
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if not problem and stamp_ns:
            answers.add(stamp_ns, esc)  # (a zero stamp is the watchdog's stop: no sample's)
    node.create_subscription(JointState, itf.absolute(itf.ESC_TOPIC, node.get_namespace()),
                             on_esc, QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    threading.Thread(target=_spin, args=(executor,), daemon=True).start()

    def publish(sim_s):
        msg = Clock()
        msg.clock.sec, msg.clock.nanosec = divmod(int(round(sim_s * 1e9)), 1_000_000_000)
        pub.publish(msg)
    return publish, answers, node


def _spin(executor):
    try:
        executor.spin()
    except Exception:   # noqa: B902 -- shutdown while spinning: the main thread ends the node
        pass


if __name__ == '__main__':
    sys.exit(main())
