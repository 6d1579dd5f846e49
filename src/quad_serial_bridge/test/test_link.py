"""The bridge's link supervisor (link.py): echoes, live limits, stop deadlines, resends."""
from quad_serial_bridge import protocol as P
from quad_serial_bridge.link import (LinkConfig, LinkSupervisor, RESEND_S, STOP_LEAD_S)

FLAGS = P.FLAG_IMU_OK


def _telemetry(seq, cmd_seq, flags=FLAGS):
    msg = P.Telemetry(1000 * seq, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, flags, cmd_seq, (1000,) * 4)
    return P.encode(msg, seq)


def _command(frame):
    """Return (seq, Command) of a command frame written by the supervisor."""
    (f,) = P.Parser().feed(frame)
    return f.seq, P.decode(f)


class Board:
    """A board in a test: echoes (or not) the SEQ of the last command it got, arms on edges."""

    def __init__(self, link, echo=True):
        self.link, self.echo = link, echo
        self.cmd_seq, self.seq, self.armed, self.t = 0, 0, False, 0.0

    def run(self, seconds, esc=None):
        """Advance in 10 ms steps: ticks, /esc_command at 50 Hz (if esc), telemetry at 50 Hz."""
        for _ in range(int(round(seconds / 0.01))):
            self.t += 0.01
            frames = [self.link.tick(self.t)[0]]
            step = int(round(self.t / 0.01))
            if esc is not None and step % 2 == 0:
                frames.append(self.link.esc_command(esc, self.t))
            for frame in frames:
                if frame is not None:
                    seq, cmd = _command(frame)
                    if self.echo:
                        self.cmd_seq = seq
                    self.armed = cmd.arm and (self.armed or max(cmd.esc_us) <= 1100)
            if step % 2 == 1:
                flags = FLAGS | (P.FLAG_ARMED if self.armed else 0)
                self.link.receive(_telemetry(self.seq, self.cmd_seq, flags), self.t + 0.001)
                self.seq = (self.seq + 1) & 0xFF


def _link(echo=True, **config):
    link = LinkSupervisor(LinkConfig(**config))
    link.port_opened(0.0)
    board = Board(link, echo)
    board.run(0.5, esc=(1000.0,) * 4)
    return link, board


def test_arming_is_refused_while_the_board_never_echoed_a_command():
    # Issue 15 item 2: the round trip used to start at 0.0, so no echo passed as fresh.
    link, board = _link(echo=False)
    assert link.last is not None and link.state(board.t) == 'up'
    ok, reason = link.request_arm(board.t)
    assert not ok and 'echoed' in reason, reason
    board.echo = True
    board.run(0.1, esc=(1000.0,) * 4)
    ok, reason = link.request_arm(board.t)
    assert ok and reason == 'arming', reason


def test_armed_link_disarms_when_the_echoes_stop():
    link, board = _link()
    assert link.request_arm(board.t)[0]
    board.run(0.2, esc=(1400.0,) * 4)
    assert link.armed
    board.echo = False                  # telemetry goes on, echoing an old command
    t_last_echo = link.echo_rx_s
    board.run(0.3, esc=(1400.0,) * 4)
    assert not link.armed and 'echoed no command' in link.disarm_reason
    assert board.t - t_last_echo >= 0.1 - STOP_LEAD_S


def test_new_limits_cap_the_very_next_frame():
    link, board = _link()
    assert link.request_arm(board.t)[0]
    board.run(0.2, esc=(1400.0,) * 4)
    seq, cmd = _command(link.esc_command((1400.0,) * 4, board.t))
    assert cmd.esc_us == (1400,) * 4
    link.configure(LinkConfig(esc_max_us=1200.0))
    seq, cmd = _command(link.esc_command((1400.0,) * 4, board.t + 0.001))
    assert cmd.esc_us == (1200,) * 4 and cmd.arm


def test_shorter_timeout_applies_at_the_next_check():
    link, board = _link()
    assert link.request_arm(board.t)[0]
    board.run(0.2, esc=(1400.0,) * 4)
    t_rx = link.last_rx_s
    link.configure(LinkConfig(telemetry_timeout_s=0.05))
    assert link.next_deadline(t_rx) <= t_rx + 0.05 - STOP_LEAD_S + 1e-9
    link.tick(t_rx + 0.05 - STOP_LEAD_S + 0.001)
    assert not link.armed and 'telemetry older than 50 ms' in link.disarm_reason


def test_telemetry_loss_is_acted_on_before_the_timeout():
    # Issue 15 item 4: the timeout bounds the stop pulse, so the bridge acts STOP_LEAD_S early
    # and says when (the tick thread sleeps until next_deadline, no 10 ms polling).
    link, board = _link()
    assert link.request_arm(board.t)[0]
    board.run(0.2, esc=(1400.0,) * 4)
    t_rx = link.last_rx_s
    t = t_rx + 0.001
    link.esc_command((1400.0,) * 4, t)
    deadline = link.next_deadline(t)
    assert deadline <= t_rx + 0.1 - STOP_LEAD_S + 1e-9
    t = t_rx + 0.1 - STOP_LEAD_S - 0.002
    while t < deadline:     # commands keep coming; only the telemetry is gone
        link.esc_command((1400.0,) * 4, t)
        t += 0.02
    frame, reason = link.tick(max(deadline, t_rx + 0.1 - STOP_LEAD_S) + 1e-4)
    assert not link.armed and reason and 'telemetry' in reason
    seq, cmd = _command(frame)
    assert not cmd.arm and cmd.esc_us == (1000,) * 4


def test_a_late_esc_command_is_covered_by_a_resend_of_the_last_one():
    link, board = _link()
    assert link.request_arm(board.t)[0]
    board.run(0.2, esc=(1400.0,) * 4)
    t = board.t
    link.esc_command((1300.0, 1400.0, 1500.0, 1600.0), t)
    assert link.tick(t + RESEND_S - 0.001)[0] is None
    assert link.next_deadline(t + 0.001) <= t + RESEND_S + 1e-9
    frame, _ = link.tick(t + RESEND_S)
    seq, cmd = _command(frame)
    assert cmd.arm and cmd.esc_us == (1300, 1400, 1500, 1600)
    # The command timeout still counts from the last /esc_command, not from the resends.
    board.t = t + RESEND_S
    while link.armed and board.t < t + 1.0:
        board.run(0.01)             # ticks (resends) and telemetry echoing them, no command
    assert 'esc_command' in link.disarm_reason
    assert 0.1 - STOP_LEAD_S <= board.t - t <= 0.1 - STOP_LEAD_S + 0.011


def test_a_board_stuck_at_one_cmd_seq_never_counts_as_an_echo():
    # The bridge's SEQ wraps through the board's frozen value every 256 frames: no false echo.
    link, board = _link(echo=False)
    for _ in range(30):
        board.run(0.3, esc=(1000.0,) * 4)
        assert link.echo_rx_s is None
        assert not link.request_arm(board.t)[0]
    assert link.tx_seq != 0 and link.counters(board.t)['command_echo_ms_median'] == 'nan'


def test_every_limit_applies_at_once():
    link, board = _link()
    link.configure(LinkConfig(arm_max_tilt_rad=0.0))
    board.link.last = board.link.last._replace(roll=0.01)
    ok, reason = link.request_arm(board.t)
    assert not ok and 'arm limit' in reason, reason
    link.configure(LinkConfig())
    assert link.request_arm(board.t)[0]
    board.run(0.2, esc=(1400.0,) * 4)
    assert link.armed
    link.configure(LinkConfig(esc_min_us=1100.0, esc_stop_us=1000.0))
    # (3000 us is no pulse at all: a fault since issue 23, test_command_safety_rules.py)
    seq, cmd = _command(link.esc_command((1050.0, 1400.0, 1500.0, 2100.0), board.t + 0.001))
    assert cmd.esc_us == (1100, 1400, 1500, 2000)
    link.configure(LinkConfig(command_timeout_s=0.05))
    link.tick(board.t + 0.001 + 0.05 - STOP_LEAD_S + 0.001)
    assert not link.armed and '/esc_command older than 50 ms' in link.disarm_reason
    link.configure(LinkConfig(esc_stop_us=950.0))
    (f,) = P.Parser().feed(link.stop_frame(board.t + 0.1))
    assert P.decode(f).esc_us == (950,) * 4


def test_a_motor_test_sends_its_pulses_at_50_hz_woken_by_next_deadline():
    # Merge of issues 15 and 16: the motor test's pulses are a timed rule of the tick thread.
    # tick sends them every 20 ms, next_deadline wakes the thread for them (not a 0.5 ms poll
    # on a stale /esc_command: a test needs none), and a telemetry loss still stops it early.
    link, board = _link()
    ok, reason = link.request_arm(board.t, test=True)
    assert ok, reason
    board.run(0.1)                      # the arming edge, no /esc_command from here on
    assert link.armed and link.test_esc is not None
    link.set_test((1200.0, 1000.0, 1000.0, 1000.0))
    t, end, next_tel = board.t, board.t + 1.0, board.t + 0.011
    sent, wakes = [], 0
    while t < end:
        deadline = link.next_deadline(t)
        assert deadline >= t + 0.0005
        t = min(deadline, next_tel)
        if t == next_tel:
            link.receive(_telemetry(board.seq, board.cmd_seq, FLAGS | P.FLAG_ARMED), t)
            board.seq = (board.seq + 1) & 0xFF
            next_tel += 0.02
            continue
        wakes += 1
        frame, reason = link.tick(t)
        assert reason is None, reason
        if frame is not None:
            seq, cmd = _command(frame)
            board.cmd_seq = seq
            sent.append((t, cmd))
    assert link.armed
    assert all(cmd.arm and cmd.esc_us == (1200, 1000, 1000, 1000) for _, cmd in sent)
    gaps = [b[0] - a[0] for a, b in zip(sent, sent[1:])]
    assert len(sent) >= 48 and max(gaps) <= 0.02 + 1e-9, (len(sent), max(gaps))
    assert wakes <= len(sent) + 5, f'{wakes} wake-ups for {len(sent)} frames'
    # Telemetry stops: the deadline brings the stop STOP_LEAD_S before the timeout.
    t_rx = link.last_rx_s
    for _ in range(1000):
        t = link.next_deadline(t)
        frame, reason = link.tick(t)
        if not link.armed:
            break
    assert not link.armed and 'telemetry' in link.disarm_reason
    assert t <= t_rx + 0.1 - STOP_LEAD_S + 0.001     # (a strict ">": one 0.5 ms re-check)
    link.end_test()
    assert link.test_esc is None and not link.armed
