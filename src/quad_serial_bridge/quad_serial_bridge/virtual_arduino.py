"""
Virtual Arduino: the stand firmware's protocol over a pseudo-terminal, with fault injection.

`virtual_arduino --link /tmp/quad_stand` opens a pty, points the symlink at its slave (the path
serial_bridge opens), sends HELLO, then every 20 ms advances the quad_plant_sim stand model
(quad_plant_sim.stand.Stand, parameters from --plant-params FILE and --plant KEY=VALUE, e.g.
`--plant sensor.noise=false`) and sends a telemetry frame. Commands are parsed as they arrive and
go through the firmware's arming and watchdog rules (firmware_logic), so the stop pulse and the
latched disarm happen here exactly when the board would do them.

When a command takes effect (--apply): `arrival` (default, what the board does: Timer1 takes the
new pulse widths at once) integrates each 20 ms period piecewise, switching the ESC pulses at
the arrival time of each command or watchdog stop (1 ms sub-step resolution), as plant_sim does
in realtime mode; `tick` holds the outputs of the end of the period over the whole period (a
command then acts from the previous sample on: zero latency, as plant_sim's lockstep).

Reset (the graph's `/serial_bridge/reset`): a SIM_RESET frame (TYPE 0x10, no payload) puts the
simulated stand back at rest at its initial attitude and restarts the noise; the firmware state
(armed, outputs, watchdog) is kept, as a reset of a physical stand would keep the board running.
The Uno firmware ignores this TYPE.

Faults, by line on the control FIFO (--control PATH) or at random rates from the command line:
  garbage N      write N random bytes now
  bitflip K      flip one random bit in each of the next K telemetry frames
  drop K         do not send the next K telemetry frames
  truncate K     send only the first half of the next K telemetry frames
  delay S        hold telemetry S seconds before sending it (until `delay 0`)
  stall S        hang S seconds: send nothing, ignore what arrives (the watchdog still runs)
  disconnect S   the port disappears for S seconds, then comes back at the same link path
                 (the board restarts: HELLO, disarmed)
  echo 0|1       0: telemetry keeps reporting the cmd_seq it has now (a board that does not
                 echo commands); 1: echo again
  droprequest K  the next K REQUEST frames are lost on the way in (never handled)
  mutestatus K   the next K STATUS frames are lost on the way out (the request is handled)
Opening the port resets an Uno (DTR): with --reset-on-open the virtual board does the same.
Each time a program opens the port (the pty's slave; this process does not hold it open), the
board goes through reset: outputs stop, nothing is sent or read for --boot-delay seconds (the
bootloader), then it boots: HELLO, disarmed, telemetry. Without it (the default) the board
sends HELLO once at start and a program that opens the port later never sees it (pyserial
drops what arrived before the open), as with a board whose DTR reset is cut.
  kill           pull the kill input to ground (latched until the board restarts)
  vbat MV        the battery voltage the board measures from now on [mV] (a battery that
                 sags in flight)
  arm_delay S    a slow board: an accepted arming edge arms only S seconds later (the arming
                 frames keep coming; telemetry says disarmed until then); 0 restores
Wiring faults (the motor test must find them): --swap-motors A,B connects ESC output A to
motor B and B to A; --reverse-motor N makes motor N spin the wrong way (thrust and reaction
torque of the opposite sign). --eeprom FILE keeps the calibration record (16 bytes, as the
board's EEPROM) across restarts; --vbat-mv sets the battery voltage the board measures.
REQUEST frames (ESC and IMU calibration, spin-up ramp, battery floor) and STATUS frames follow
the firmware (firmware_logic.py); the telemetry's pulses are what the pins carry (ramp, kill).
Events (outputs changed, watchdog trips, faults, HELLO) go to --events as JSON lines with
time.monotonic() stamps, so a test can see when the motors got the stop pulse: a frame or a
fault at the moment this process read it, a watchdog trip at the firmware's deadline (100 ms
after the last command; `noticed_t` is when this process got to it).
"""
import argparse
import collections
import json
import math
import os
import random
import select
import sys
import time
import tty

import yaml

from quad_attitude_control import interface as itf

from . import protocol as P
from .firmware_logic import applied_at, FirmwareLogic
from .stand import load_plant_file, StandAdapter

FW_VERSION = (1, 2)
STATUS_EVERY = 10           # a STATUS frame every 10th telemetry frame (5 Hz), as the firmware


class PtyPort:
    """The slave side of a pty is the serial port; the master side is the board's UART."""

    def __init__(self, link=None):
        """Remember the symlink path (None: only print the slave path)."""
        self.link = link
        self.master = None
        self._slave = None
        self.path = None
        self._poll = None

    def open(self):
        """Create the pty in raw mode and point the link at it (atomically)."""
        self.master, self._slave = os.openpty()
        tty.setraw(self._slave)
        os.set_blocking(self.master, False)
        self.path = os.ttyname(self._slave)
        if self.link:
            tmp = f'{self.link}.tmp{os.getpid()}'
            if os.path.lexists(tmp):
                os.unlink(tmp)
            os.symlink(self.path, tmp)
            os.replace(tmp, self.link)

    def release_slave(self):
        """Close this process's copy of the slave, so `host_open` sees when others open it."""
        if self._slave is not None:
            os.close(self._slave)
            self._slave = None
        self._poll = select.poll()
        self._poll.register(self.master, select.POLLHUP)

    def host_open(self):
        """Return True while some program has the serial port (the slave) open."""
        if self.master is None:
            return False
        if self._poll is None:
            return True
        return not any(ev & select.POLLHUP for _, ev in self._poll.poll(0))

    def close(self):
        """Remove the link and close both ends: the port has disappeared."""
        if self.link and os.path.lexists(self.link):
            os.unlink(self.link)
        for fd in (self.master, self._slave):
            if fd is not None:
                os.close(fd)
        self.master = self._slave = None
        self._poll = None

    def write(self, data):
        """Write what fits; a UART with nobody listening loses bytes, it does not block."""
        try:
            os.write(self.master, data)
        except (BlockingIOError, OSError):
            pass

    def read(self):
        """Return the bytes waiting (b'' if none)."""
        try:
            return os.read(self.master, 4096)
        except (BlockingIOError, OSError):
            return b''


class Faults:
    """Pending and random faults applied to outgoing telemetry frames."""

    def __init__(self, rng, bitflip_rate=0.0, drop_rate=0.0, garbage_rate=0.0):
        """Random rates are probabilities per telemetry frame."""
        self.rng = rng
        self.rates = {'bitflip': bitflip_rate, 'drop': drop_rate, 'garbage': garbage_rate}
        self.pending = collections.Counter()
        self.delay_s = 0.0
        self.stall_until = 0.0
        self.counts = collections.Counter()

    def apply(self, frame):
        """Return the bytes to send for one telemetry frame (maybe empty, cut or corrupted)."""
        rng = self.rng
        if self._take('drop'):
            return b''
        data = bytearray(frame)
        if self._take('truncate'):
            data = data[:len(data) // 2]
        if self._take('bitflip'):
            i = rng.randrange(len(data))
            data[i] ^= 1 << rng.randrange(8)
        if self.rates['garbage'] and rng.random() < self.rates['garbage']:
            self.counts['garbage'] += 1
            data = bytearray(rng.getrandbits(8) for _ in range(rng.randint(1, 16))) + data
        return bytes(data)

    def _take(self, kind):
        if self.pending[kind] > 0:
            self.pending[kind] -= 1
        elif not (self.rates.get(kind) and self.rng.random() < self.rates[kind]):
            return False
        self.counts[kind] += 1
        return True


class VirtualArduino:
    """The 50 Hz loop of the virtual board: plant, telemetry, commands, watchdog, faults."""

    def __init__(self, port, stand, faults, rate_hz=50.0, events=None, control=None,
                 apply='arrival', reset_on_open=False, boot_delay_s=0.5, swap=(),
                 eeprom=None, vbat_mv=16800):
        """Wire the pty, the stand adapter, the faults, and optional event and control files."""
        if apply not in ('arrival', 'tick'):
            raise ValueError(f"apply must be 'arrival' or 'tick', got {apply!r}.")
        self.motor_of_pin = [0, 1, 2, 3]      # wiring: ESC output i drives motor motor_of_pin[i]
        for a, b in swap:
            self.motor_of_pin[a - 1], self.motor_of_pin[b - 1] = \
                self.motor_of_pin[b - 1], self.motor_of_pin[a - 1]
        self.eeprom = eeprom
        self.vbat_mv = int(vbat_mv)
        self.arm_delay_s = 0.0      # `arm_delay S`: a board that arms S seconds after the edge
        self._n_tel = 0
        self.port, self.stand, self.faults = port, stand, faults
        self.apply = apply
        self._last_tick = None      # monotonic time [s] the stand was integrated up to
        self._held = None           # ESC pulses [us] at the start of the current period
        self._segments = []         # (monotonic time [s], FirmwareLogic snapshot) output changes
        self.resets = 0
        self.period_s = 1.0 / rate_hz
        self.rate_hz = rate_hz
        self.events = events
        self.control = control
        self._control_buf = b''
        self.parser = P.Parser()
        self.tx_seq = 0
        self.delayed = collections.deque()
        self.reconnect_at = None
        self.t0 = time.monotonic()
        self.logic = FirmwareLogic(self.t0, record=self._read_eeprom())
        self.reset_on_open = reset_on_open
        self.boot_delay_s = boot_delay_s
        self._host_open = False
        self._boot_at = None        # in reset (bootloader) until this monotonic time [s]
        self._frozen_echo = None    # `echo 0`: the cmd_seq telemetry keeps reporting
        self._last_tel_t = None     # when the last telemetry frame went out
        self._mode = P.MODE_FLIGHT   # the board's mode as last logged

    def log(self, event, t=None, **fields):
        """Append one JSON event line (monotonic time t [s], now unless given)."""
        if self.events:
            fields.update(t=time.monotonic() if t is None else t, event=event)
            self.events.write(json.dumps(fields) + '\n')
            self.events.flush()

    def boot(self):
        """Start (or restart) the firmware: disarmed, stop pulse, HELLO."""
        now = time.monotonic()
        self.logic = FirmwareLogic(now, record=self._read_eeprom())
        self._mark(now)
        self.parser.reset()
        self.tx_seq = 0
        self.delayed.clear()
        hello = P.Hello(P.PROTOCOL_VERSION, *FW_VERSION, 0x01, int(self.rate_hz))
        self._send(P.encode(hello, self._next_seq()))
        self._send_status(now)
        self.log('hello', esc_us=list(self.logic.esc_us))

    # ---- before propellers spin: outputs, requests, STATUS, EEPROM -----------------------
    def _mark(self, now):
        """Record an output change (a snapshot the pulse interrupt would read) at `now`."""
        self._segments.append((now, self.logic.snapshot()))

    def _send_status(self, now):
        self.logic.vbat_mv = self.vbat_mv
        frame = P.encode(self.logic.status(now), self._next_seq())
        if self.faults.pending['mutestatus'] > 0:
            self.faults.pending['mutestatus'] -= 1
            return
        self._send(frame)

    def _log_mode(self, now, cause):
        """Log a change of the board's mode (ESC calibration) with the pulses it applies."""
        if self.logic.mode != self._mode:
            self._mode = self.logic.mode
            self.log('mode', mode=P.MODE_NAMES[self._mode], cause=cause, result=self.logic.req[2],
                     esc_us=list(self.logic.applied(now)))

    def _read_eeprom(self):
        if self.eeprom and os.path.exists(self.eeprom):
            with open(self.eeprom, 'rb') as f:
                return f.read(16)
        return None

    def _write_eeprom(self):
        if self.logic.record_dirty:
            self.logic.record_dirty = False
            if self.eeprom:
                data = self.logic.record() if self.logic.valid or self.logic.cal_stored \
                    else b'\xff' * 16
                with open(self.eeprom, 'wb') as f:
                    f.write(data)

    def _request(self, frame, now):
        req = P.decode(frame)
        if req is None:
            return
        if self.faults.pending['droprequest'] > 0:
            self.faults.pending['droprequest'] -= 1
            self.log('request_lost', code=req.code, req_id=req.req_id)
            return
        self.logic.vbat_mv = self.vbat_mv
        res = self.logic.request(req, now)
        self._mark(now)
        self._write_eeprom()
        self.log('request', code=req.code, arg=req.arg, value=req.value, req_id=req.req_id,
                 result=res)
        self._log_mode(now, 'request')
        self._send_status(now)

    def motors(self, pins):
        """Return the pulses [us] at the motors 1..4 of the pulses at the ESC outputs."""
        out = [0.0] * 4
        for i, u in enumerate(pins):
            out[self.motor_of_pin[i]] = u
        return out

    def _next_seq(self):
        seq = self.tx_seq
        self.tx_seq = (self.tx_seq + 1) & 0xFF
        return seq

    def _send(self, data):
        if self.reset_on_open and not (self._host_open and self.port.host_open()):
            return      # nobody listening (a USB serial chip drops it), or the reset is due
        if data and self.port.master is not None:
            self.port.write(data)

    def _open_port(self):
        self.port.open()
        if self.reset_on_open:
            self.port.release_slave()
            self._host_open = False

    def _watch_dtr(self, now):
        """--reset-on-open: a program opening the port resets the board; return True if open."""
        if not self.reset_on_open:
            return True
        is_open = self.port.host_open()
        if is_open and not self._host_open:
            self.logic = FirmwareLogic(now)     # in reset the ESC pins float: motors stop
            self._mark(now)
            self._boot_at = now + self.boot_delay_s
            self.log('dtr_reset', t=now, boot_at=self._boot_at)
        self._host_open = is_open
        if self._boot_at is not None and now >= self._boot_at:
            self._boot_at = None
            self.boot()
        return is_open

    def run(self):
        """Loop until interrupted."""
        self._open_port()
        print(f'virtual_arduino: serial port {self.port.path}'
              + (f' (link {self.port.link})' if self.port.link else '')
              + (' (resets when opened)' if self.reset_on_open else ''), flush=True)
        self.boot()
        next_tick = time.monotonic() + self.period_s
        while True:
            now = time.monotonic()
            host = self._watch_dtr(now)
            wake = [next_tick]
            if self.logic.armed:
                wake.append(self.logic.deadline_s() + 1e-4)
            if self.delayed:
                wake.append(self.delayed[0][0])
            if self._boot_at is not None:
                wake.append(self._boot_at)
            if self.reset_on_open:
                wake.append(now + 0.005)    # a pty reports no open: look every 5 ms
            # Nobody has the port open: the master end only reports a hang-up, do not wait on it.
            master = self.port.master if host else None
            fds = [fd for fd in (master, self.control) if fd is not None]
            ready, _, _ = select.select(fds, [], [], max(0.0, min(wake) - now))
            now = time.monotonic()
            if master is not None and master in ready:
                self._receive(self.port.read(), now)
            if self.control is not None and self.control in ready:
                self._read_control(now)
            self._watchdog(now)
            self._maybe_reconnect(now)
            if now >= next_tick:
                self._tick(now, next_tick)
                next_tick += self.period_s
                behind = int((now - next_tick) / self.period_s)
                if behind > 0:
                    # Woke more than a period late: the stand lives on through the periods
                    # missed (no telemetry for them, as a board whose loop stalled), so its
                    # time stays the clock's and the grid of t_us keeps its phase.
                    self._integrate_missed(now, behind)
                    next_tick += behind * self.period_s
            while self.delayed and self.delayed[0][0] <= now:
                self._send(self.delayed.popleft()[1])

    def _receive(self, data, now):
        if not data or now < self.faults.stall_until or self._boot_at is not None:
            return
        for frame in self.parser.feed(data):
            if frame.type == P.TYPE_SIM_RESET and not frame.payload:
                self._sim_reset(now)
                continue
            if frame.type == P.TYPE_REQUEST:
                self._request(frame, now)
                continue
            cmd = P.decode(frame)
            if isinstance(cmd, P.Command):
                before = (self.logic.esc_us, self.logic.armed)
                self.logic.arm_delay_s = self.arm_delay_s
                self.logic.command(cmd, frame.seq, now)
                self.log('command', esc_us=list(cmd.esc_us), arm=cmd.arm, seq=frame.seq)
                if (self.logic.esc_us, self.logic.armed) != before:
                    self._mark(now)
                    self.log('outputs', esc_us=list(self.logic.esc_us), armed=self.logic.armed,
                             seq=frame.seq, cause='command')

    def _sim_reset(self, now):
        """Put the simulated stand back at its initial state; the period restarts now."""
        self.stand.reset()
        self.resets += 1
        self._last_tick = now
        self._held = self.logic.snapshot()
        self._segments.clear()
        self.log('sim_reset', resets=self.resets, esc_us=list(self.logic.esc_us))

    def _watchdog(self, now):
        # The firmware's watchdog fires at its deadline (simavr: 99 ms after the last command);
        # this process may wake later on a loaded machine, so the stop pulse is applied to the
        # stand, and logged (t; noticed_t is when it was seen), at the deadline, not at `now`.
        deadline = self.logic.deadline_s()
        if self.logic.check(now):
            at = min(now, deadline)
            self._segments.append((at, self.logic.snapshot()))
            self.log('watchdog_trip', t=at, esc_us=list(self.logic.esc_us), armed=False,
                     last_command_t=self.logic.last_cmd_s, noticed_t=now)
        elif self.logic.mode != self._mode:
            self._mark(min(now, deadline))
        self._log_mode(min(now, deadline), 'comms watchdog')

    def _integrate(self, now):
        """Advance the stand one period with the outputs as they were (see --apply)."""
        n = self.stand.substeps_per_step
        if self.apply == 'tick' or self._last_tick is None or self._held is None:
            self._advance(self.logic.snapshot(), now, now, n)
        else:
            done, held, h = 0, self._held, self.stand.substep_s
            for t, snap in self._segments:
                at = min(max(int(round((t - self._last_tick) / h)), done), n)
                self._advance(held, self._last_tick + done * h, now, at - done)
                done, held = at, snap
            self._advance(held, self._last_tick + done * h, now, n - done)
        self._segments.clear()
        self._held = self.logic.snapshot()
        self._last_tick = now

    def _advance(self, snap, t0, t_end, k):
        """Advance k sub-steps from t0 with the pins of `snap` (the ramp: step by step)."""
        if k <= 0:
            return
        h = self.stand.substep_s
        armed_at, ramp_s = snap[2], snap[3]
        ramping = snap[0] == 'armed' and armed_at is not None and t0 < armed_at + ramp_s
        if not ramping:
            # held for the piece; the comms watchdog's stop is applied by _watchdog
            pins = applied_at(snap, t0 if self.apply == 'arrival' else t_end)
            self.stand.advance(self.motors(pins), k)
            return
        for j in range(k):
            self.stand.advance(self.motors(applied_at(snap, t0 + (j + 1) * h)), 1)

    def _integrate_missed(self, now, periods):
        """Advance the stand `periods` whole periods with the outputs as they are now."""
        self._advance(self.logic.snapshot(), now, now, periods * self.stand.substeps_per_step)
        self.log('ticks_missed', t=now, periods=periods)

    def _tick(self, now, scheduled):
        """One period: integrate, then the telemetry of the sample due at `scheduled` [s]."""
        self._integrate(now)
        if self._boot_at is not None:
            return      # in the bootloader: the firmware does not run
        if self.logic.update(now):
            self._mark(now)
            self._log_mode(now, 'mode timer')
            self._send_status(now)
        if self.port.master is None or now < self.faults.stall_until:
            return
        att, rates = self.stand.measure()
        # The board's gyro reads body rates (the firmware's telemetry p, q, r), not the
        # model's Euler rates: serial_bridge converts them back, as for the real board.
        rates = itf.euler_to_body_rates(att[0], att[1], *rates)
        if self.logic.imu_sample(att, rates, now):
            self._write_eeprom()
            self._send_status(now)
        (roll, pitch, yaw), (p, q, r) = self.logic.correct(att, rates)
        # The board's loop samples on its timer's grid: t_us is the time the sample was due,
        # not this process's (late, under load) wake-up (issue 26: stamps off the grid).
        t_us = int(round((scheduled - self.t0) * 1e6)) & 0xFFFFFFFF
        cmd_seq = self.logic.cmd_seq if self._frozen_echo is None else self._frozen_echo
        msg = P.Telemetry(t_us, roll, pitch, yaw, p, q, r, self.logic.flags(),
                          cmd_seq, self.logic.applied(now))
        seq = self._next_seq()
        self.logic.telemetry_sent(seq, now)
        data = self.faults.apply(P.encode(msg, seq))
        if data:
            self._last_tel_t = now
        if self.faults.delay_s > 0.0:
            self.delayed.append((now + self.faults.delay_s, data))
        else:
            self._send(data)
        self._n_tel += 1
        if self._n_tel >= STATUS_EVERY:
            self._n_tel = 0
            self._send_status(now)

    def _read_control(self, now):
        try:
            self._control_buf += os.read(self.control, 4096)
        except (BlockingIOError, OSError):
            return
        *lines, self._control_buf = self._control_buf.split(b'\n')
        for line in lines:
            words = line.decode(errors='replace').split()
            if words:
                self._fault(words, now)

    def _fault(self, words, now):
        kind, arg = words[0], float(words[1]) if len(words) > 1 else 1.0
        f = self.faults
        if kind == 'garbage':
            self._send(bytes(f.rng.getrandbits(8) for _ in range(int(arg))))
        elif kind in ('droprequest', 'mutestatus'):
            f.pending[kind] += int(arg)
        elif kind in ('bitflip', 'drop', 'truncate'):
            f.pending[kind] += int(arg)
            # The last frame that went out whole: a telemetry loss counts from it.
            self.log('fault', kind=kind, arg=arg, last_telemetry_t=self._last_tel_t)
            return
        elif kind == 'echo':
            self._frozen_echo = None if arg else self.logic.cmd_seq
        elif kind == 'delay':
            f.delay_s = arg
        elif kind == 'stall':
            f.stall_until = now + arg
        elif kind == 'vbat':
            self.vbat_mv = int(arg)
        elif kind == 'arm_delay':
            self.arm_delay_s = arg
        elif kind == 'kill':
            self.logic.kill(now)
            self._mark(now)
        elif kind == 'disconnect':
            self.port.close()
            self.logic = FirmwareLogic(now)   # USB-powered board: unpowered, outputs stop
            self._mark(now)
            self.reconnect_at = now + arg
        else:
            self.log('unknown_fault', words=words)
            return
        self.log('fault', kind=kind, arg=arg)

    def _maybe_reconnect(self, now):
        if self.reconnect_at is not None and now >= self.reconnect_at:
            self.reconnect_at = None
            self._open_port()
            print(f'virtual_arduino: serial port back at {self.port.path}', flush=True)
            self.boot()


def _open_control(path):
    if not os.path.exists(path):
        os.mkfifo(path)
    # Read-write so the FIFO never reports end-of-file when a writer closes it.
    return os.open(path, os.O_RDWR | os.O_NONBLOCK)


def parse_args(argv):
    """Return the parsed command line."""
    ap = argparse.ArgumentParser(prog='virtual_arduino', description=__doc__.split('\n')[0])
    ap.add_argument('--link', help='symlink path to the serial port (e.g. /tmp/quad_stand)')
    ap.add_argument('--rate', type=float, default=50.0, help='telemetry rate [Hz]')
    ap.add_argument('--control', help='FIFO path for fault commands (created if missing)')
    ap.add_argument('--events', help='JSON-lines event log path')
    ap.add_argument('--seed', type=int, default=0)
    ap.add_argument('--bitflip-rate', type=float, default=0.0, help='per telemetry frame')
    ap.add_argument('--drop-rate', type=float, default=0.0, help='per telemetry frame')
    ap.add_argument('--garbage-rate', type=float, default=0.0, help='per telemetry frame')
    ap.add_argument('--initial', type=float, nargs=3, default=None,
                    metavar=('ROLL', 'PITCH', 'YAW'),
                    help='initial attitude [rad] (default: the plant parameters initial.*)')
    ap.add_argument('--plant-params', metavar='FILE',
                    help='plant_sim parameter file (e.g. config/plant_sim.yaml)')
    ap.add_argument('--plant', action='append', default=[], metavar='KEY=VALUE',
                    help='plant parameter override, e.g. sensor.noise=false (repeatable)')
    ap.add_argument('--apply', choices=('arrival', 'tick'), default='arrival',
                    help='when a command takes effect: at its arrival (sub-step) or per tick')
    ap.add_argument('--reset-on-open', action='store_true',
                    help='reset like an Uno when a program opens the port (DTR): HELLO after '
                    '--boot-delay')
    ap.add_argument('--boot-delay', type=float, default=0.5, metavar='S',
                    help='--reset-on-open: seconds in the bootloader before the firmware runs')
    ap.add_argument('--swap-motors', action='append', default=[], metavar='A,B',
                    help='wiring fault: ESC outputs A and B drive each other\'s motor')
    ap.add_argument('--reverse-motor', action='append', type=int, default=[], metavar='N',
                    help='wiring fault: motor N (1..4) spins the wrong way')
    ap.add_argument('--eeprom', metavar='FILE', help='file kept as the board\'s EEPROM')
    ap.add_argument('--vbat-mv', type=int, default=None,
                    help='battery voltage the board measures [mV] (default: battery.voltage)')
    args, _ros = ap.parse_known_args(argv)
    try:
        args.plant_values = plant_values(args.plant_params, args.plant)
    except (OSError, ValueError) as exc:
        ap.error(str(exc))
    if not 0.0 <= args.boot_delay <= 10.0:
        ap.error(f'--boot-delay must be within [0, 10] s, got {args.boot_delay}.')
    for name in ('bitflip_rate', 'drop_rate', 'garbage_rate'):
        if not 0.0 <= getattr(args, name) <= 1.0:
            ap.error(f'--{name.replace("_", "-")} must be a probability in [0, 1].')
    args.swap = []
    for item in args.swap_motors:
        try:
            a, b = (int(x) for x in item.split(','))
        except ValueError:
            ap.error(f'--swap-motors {item!r} must be two motor numbers, e.g. 2,3.')
        if not (1 <= a <= 4 and 1 <= b <= 4 and a != b):
            ap.error(f'--swap-motors {item!r}: two different motors in 1..4.')
        args.swap.append((a, b))
    if any(not 1 <= m <= 4 for m in args.reverse_motor):
        ap.error('--reverse-motor takes a motor number in 1..4.')
    return args


def plant_values(path, overrides):
    """Return flat plant parameters of `path` (or {}) updated with KEY=VALUE overrides."""
    from quad_plant_sim.params import flatten, resolve
    params = flatten(load_plant_file(path)) if path else {}
    for item in overrides:
        key, sep, text = item.partition('=')
        if not sep or not key:
            raise ValueError(f'--plant {item!r} must be KEY=VALUE, e.g. sensor.noise=false.')
        value = yaml.safe_load(text)
        if isinstance(value, float) and not math.isfinite(value):
            raise ValueError(f'--plant {key} must be finite, got {text}.')
        params[key] = value
    resolve(params)         # one-sentence ValueError for a bad name or value
    return params


def main(argv=None):
    """Run the virtual Arduino until Ctrl-C."""
    args = parse_args(sys.argv[1:] if argv is None else argv)
    events = open(args.events, 'a') if args.events else None
    control = _open_control(args.control) if args.control else None
    faults = Faults(random.Random(args.seed), args.bitflip_rate, args.drop_rate,
                    args.garbage_rate)
    stand = StandAdapter(args.plant_values, attitude0=args.initial,
                         reversed_motors=args.reverse_motor)
    vbat = args.vbat_mv if args.vbat_mv is not None else round(
        1e3 * float(args.plant_values.get('battery.voltage', 16.8)))
    board = VirtualArduino(PtyPort(args.link), stand, faults, args.rate, events, control,
                           args.apply, args.reset_on_open, args.boot_delay, swap=args.swap,
                           eeprom=args.eeprom, vbat_mv=vbat)
    try:
        board.run()
    except KeyboardInterrupt:
        pass
    finally:
        board.port.close()
        if events:
            events.close()


if __name__ == '__main__':
    main()
