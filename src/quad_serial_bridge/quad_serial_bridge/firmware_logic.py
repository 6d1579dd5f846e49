"""
The firmware's arming and watchdog rules in Python, for the virtual Arduino (pure).

Mirrors handle_command() and the comms watchdog of firmware/quad_stand/quad_stand.ino, so the
virtual Arduino fails safe exactly like the board: boots disarmed at the stop pulse; arms only
on a 0 -> 1 edge of the arm flag with the IMU working and all four pulses at or below
ESC_ARM_MAX_US; no valid command for COMMS_TIMEOUT_S -> stop pulse and latched disarm.
"""
from . import protocol as P

ESC_MIN_US = 1000
ESC_MAX_US = 2000
ESC_STOP_US = 1000
ESC_ARM_MAX_US = 1100
COMMS_TIMEOUT_S = 0.100


class FirmwareLogic:
    """Arming state, comms watchdog and ESC outputs [us] of one stand; times in seconds."""

    def __init__(self, now_s, imu_ok=True):
        """Boot: disarmed, stop pulse, no command seen yet."""
        self.armed = False
        self.arm_ready = False
        self.imu_ok = imu_ok
        self.link_timeout = True
        self.wd_tripped = False
        self.cmd_seq = 0
        self.last_cmd_s = now_s - COMMS_TIMEOUT_S
        self.esc_us = (ESC_STOP_US,) * 4

    def _stop(self):
        self.armed = False
        self.esc_us = (ESC_STOP_US,) * 4

    def command(self, cmd, seq, now_s):
        """Apply one valid Command (as the firmware's handle_command)."""
        # A command ending a gap longer than the timeout (buffered while the loop stalled)
        # latches the trip first: it must not resume the motors without a new arm edge.
        self.check(now_s)
        self.last_cmd_s = now_s
        self.link_timeout = False
        self.cmd_seq = seq
        if not cmd.arm:
            self._stop()
            self.arm_ready = True
            return
        if not self.armed:
            low = all(u <= ESC_ARM_MAX_US for u in cmd.esc_us)
            if not (self.arm_ready and self.imu_ok and low):
                self.arm_ready = False
                return
            self.armed = True
            self.wd_tripped = False
        self.esc_us = tuple(min(max(int(u), ESC_MIN_US), ESC_MAX_US) for u in cmd.esc_us)

    def deadline_s(self):
        """Return the time at which the comms watchdog fires if no command arrives."""
        return self.last_cmd_s + COMMS_TIMEOUT_S

    def check(self, now_s):
        """Run the comms watchdog; return True when it just disarmed the motors."""
        if now_s - self.last_cmd_s <= COMMS_TIMEOUT_S:
            return False
        self.link_timeout = True
        self.arm_ready = False
        if self.armed:
            self.wd_tripped = True
            self._stop()
            return True
        return False

    def flags(self):
        """Return the telemetry status flags."""
        return ((P.FLAG_ARMED if self.armed else 0) | (P.FLAG_IMU_OK if self.imu_ok else 0)
                | (P.FLAG_LINK_TIMEOUT if self.link_timeout else 0)
                | (P.FLAG_WD_TRIPPED if self.wd_tripped else 0))
