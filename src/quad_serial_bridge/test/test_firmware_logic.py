"""The firmware's arming and comms-watchdog rules (firmware_logic.py mirrors quad_stand.ino)."""
from quad_serial_bridge import protocol as P
from quad_serial_bridge.firmware_logic import COMMS_TIMEOUT_S, ESC_STOP_US, FirmwareLogic

FLY = (1200, 1300, 1400, 1500)


def _cmd(esc, arm):
    return P.Command(esc_us=tuple(esc), arm=arm)


def _armed_and_flying(t):
    fw = FirmwareLogic(t)
    fw.command(_cmd((1000,) * 4, False), 1, t + 0.02)      # arm 0: the next 1 is an edge
    fw.command(_cmd((1000,) * 4, True), 2, t + 0.04)       # the edge, at the stop pulse
    fw.command(_cmd(FLY, True), 3, t + 0.06)
    assert fw.armed and fw.esc_us == FLY
    return fw


def test_a_command_after_a_gap_past_the_timeout_does_not_resume_the_motors():
    # The loop stalled (commands buffered) for longer than the comms timeout: the first command
    # it then reads latches the trip instead of flying on.
    fw = _armed_and_flying(0.0)
    fw.command(_cmd(FLY, True), 4, 0.06 + COMMS_TIMEOUT_S + 0.02)
    assert not fw.armed and fw.esc_us == (ESC_STOP_US,) * 4
    assert fw.flags() & P.FLAG_WD_TRIPPED
    fw.command(_cmd(FLY, True), 5, 0.06 + COMMS_TIMEOUT_S + 0.04)   # arm 1 again: no edge
    assert not fw.armed
    fw.command(_cmd((1000,) * 4, False), 6, 0.06 + COMMS_TIMEOUT_S + 0.06)
    fw.command(_cmd((1000,) * 4, True), 7, 0.06 + COMMS_TIMEOUT_S + 0.08)   # a new edge
    assert fw.armed


def test_commands_inside_the_timeout_keep_flying():
    fw = _armed_and_flying(0.0)
    fw.command(_cmd(FLY, True), 4, 0.06 + COMMS_TIMEOUT_S - 0.001)
    assert fw.armed and fw.esc_us == FLY and not fw.flags() & P.FLAG_WD_TRIPPED
