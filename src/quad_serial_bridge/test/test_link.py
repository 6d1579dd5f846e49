"""The bridge's link supervisor (link.py): echoes, live limits, stop deadlines, resends."""
from quad_serial_bridge import protocol as P
from quad_serial_bridge.link import (LinkConfig, LinkSupervisor, RESEND_S, STOP_LEAD_S)

FLAGS = P.FLAG_IMU_OK


def _telemetry(seq, cmd_seq, flags=FLAGS):
    msg = P.Telemetry(1000 * seq, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, flags, cmd_seq, (1000,) * 4)
    return P.encode(msg, seq)


def _command(frame):
    """Return (seq, Command) of the command frame among the bytes the supervisor wrote."""
    (f,) = [f for f in P.Parser().feed(frame) if f.type == P.TYPE_COMMAND]
    return f.seq, P.decode(f)


class Board:
    """A board in a test: echoes (or not) the SEQ of the last command it got, arms on edges."""

    def __init__(self, link, echo=True):
        self.link, self.echo = link, echo
        self.cmd_seq, self.seq, self.armed, self.t = 0, 0, False, 0.0
        self.ramp_ms, self.floor_mv, self.orientation = 1000, 0, 0
        self.mode, self.requests = P.MODE_FLIGHT, []

    def answer(self, req):
        """Apply a settings REQUEST and answer it with a STATUS, as the firmware does."""
        if req.code == P.REQ_RAMP_MS:
            self.ramp_ms = req.value
        elif req.code == P.REQ_BATTERY:
            self.floor_mv = req.value
        elif req.code == P.REQ_ORIENTATION:
            self.orientation = req.arg
        self.requests.append((self.t, req))
        result = P.RES_OK
        if req.code == P.REQ_ESC_CAL_START:
            self.mode, result = P.MODE_ESC_CAL_HIGH, P.RES_BUSY
        elif req.code == P.REQ_ESC_CAL_ABORT:
            self.mode = P.MODE_FLIGHT
        st = P.Status(self.mode, 0, req.req_id, req.code, result, self.orientation,
                      self.ramp_ms, 0, self.floor_mv, (0.0,) * 3, (0.0,) * 2)
        self.link.receive(P.encode(st, self.seq), self.t + 0.001)
        self.seq = (self.seq + 1) & 0xFF

    def run(self, seconds, esc=None):
        """Advance in 10 ms steps: ticks, /esc_command at 50 Hz (if esc), telemetry at 50 Hz."""
        for _ in range(int(round(seconds / 0.01))):
            self.t += 0.01
            frames = [self.link.tick(self.t)[0]]
            step = int(round(self.t / 0.01))
            if esc is not None and step % 2 == 0:
                frames.append(self.link.esc_command(esc, self.t))
            for f in P.Parser().feed(b''.join(x for x in frames if x is not None)):
                msg = P.decode(f)
                if isinstance(msg, P.Request):
                    self.answer(msg)
                    continue
                if self.echo:
                    self.cmd_seq = f.seq
                self.armed = msg.arm and (self.armed or max(msg.esc_us) <= 1100)
            if step % 2 == 1 and not getattr(self, 'mute', False):
                flags = FLAGS | (P.FLAG_ARMED if self.armed else 0) | (
                    P.FLAG_ESC_CAL if self.mode != P.MODE_FLIGHT else 0)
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
    link.set_test(1, 1200.0)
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


def test_a_disarm_by_the_tick_writes_the_stop_command_at_once():
    # Issue 23 item 2: the motor test's own frames reset the keepalive timer, so the stop
    # command after a telemetry loss waited up to one more keepalive period (20 ms).
    link, board = _link()
    assert link.request_arm(board.t, test=True)[0]
    board.run(0.1)
    link.set_test(2, 1250.0)
    t = board.t
    for _ in range(1000):
        t = link.next_deadline(t)
        frame, _ = link.tick(t)
        if not link.armed:
            break
    assert not link.armed and 'telemetry' in link.disarm_reason
    seq, cmd = _command(frame)
    assert not cmd.arm and cmd.esc_us == (1000,) * 4


def test_the_motor_test_pulses_ignore_esc_min_and_cap_the_test_pulse():
    # Issue 23 item 1: with esc_min_us 1500 every "stop" pulse was clamped up to 1500 us.
    link, board = _link(esc_min_us=1500.0)
    assert link.request_arm(board.t, test=True)[0]
    board.run(0.1)
    link.set_test(3, 1250.0)
    assert link.test_esc == (1000.0, 1000.0, 1250.0, 1000.0)
    link.set_test(4, 1900.0)
    assert link.test_esc == (1000.0, 1000.0, 1000.0, 1300.0)   # motor_test's cap
    link.configure(LinkConfig(esc_min_us=1100.0, esc_max_us=1280.0, esc_stop_us=1050.0))
    board.run(0.05)                     # the limits in force apply to the next test frame
    assert link.test_esc == (1050.0, 1050.0, 1050.0, 1280.0)


def test_requests_have_their_own_ids_and_are_resent_until_answered():
    # Issue 23 item 5: replies matched on the newest STATUS and the frames' shared 8-bit SEQ.
    link, board = _link()
    first = link.request(P.REQ_STATUS)
    second = link.request(P.REQ_STATUS)
    assert first != second and P.REQ_ID_NONE not in (first, second)
    lost = [0]
    answer = board.answer

    def lossy(req):                     # the first send of each request is lost
        lost[0] += 1
        if lost[0] % 2:
            return
        answer(req)
    board.answer = lossy
    board.run(0.5)
    assert link.request_result(first) is not None and link.request_result(second) is not None
    assert link.request_result(first).req_id == first and link.request_resends >= 2
    # A request the board never answers is given up, its answer never invented.
    board.answer = lambda req: None
    never = link.request(P.REQ_STATUS)
    board.run(3.5)
    assert link.request_failed(never) and link.request_result(never) is None


def test_arming_waits_for_the_board_to_confirm_its_settings():
    # Issue 23 item 8: a battery floor the board never confirmed let arming succeed.
    link, board = _link(battery_min_v=14.0)
    board.answer = lambda req: None
    board.floor_mv = 0
    link.status = link.status._replace(vbat_min_mv=0)
    board.run(0.5, esc=(1000.0,) * 4)
    ok, reason = link.request_arm(board.t)
    assert not ok and 'battery_min_v 14' in reason and 'not confirmed' in reason, reason
    assert link.unconfirmed() == {'battery_min_v': (14000, 0)}


def test_telemetry_loss_aborts_an_esc_calibration_and_stops_the_keepalives():
    # Issue 23 item 4: the stop keepalives used to hold the board at 2000 us whatever the
    # telemetry did (the firmware allowed 30 s).
    link, board = _link()
    start = link.request(P.REQ_ESC_CAL_START, P.PROPS_OFF)
    board.run(0.2)
    assert link.request_result(start, final=False).req_result == P.RES_BUSY and link.esc_cal
    board.mute = True                   # telemetry lost; the board still reads commands
    t_last = link.last_rx_s
    sent = []
    t = board.t
    while t < t_last + 0.3:
        t = link.next_deadline(t)
        frame, _ = link.tick(t)
        sent += [(t, f.type, P.decode(f)) for f in P.Parser().feed(frame or b'')]
    aborts = [t for t, kind, m in sent if kind == P.TYPE_REQUEST
              and m.code == P.REQ_ESC_CAL_ABORT]
    assert aborts and aborts[0] <= t_last + 0.1 - STOP_LEAD_S + 0.001, (aborts, t_last)
    assert not [t for t, kind, _ in sent if kind == P.TYPE_COMMAND and t > aborts[0]]
    assert 'telemetry' in link.cal_abort_reason
    assert not [t for t, kind, m in sent if kind == P.TYPE_REQUEST
                and m.code == P.REQ_ESC_CAL_START]
