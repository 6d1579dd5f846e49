"""
The firmware's arming and watchdog rules in Python, for the virtual Arduino (pure).

Mirrors handle_command() and the comms watchdog of firmware/quad_stand/quad_stand.ino, so the
virtual Arduino fails safe exactly like the board: boots disarmed at the stop pulse; arms only
on a 0 -> 1 edge of the arm flag with the IMU working and all four pulses at or below
ESC_ARM_MAX_US; no valid command for COMMS_TIMEOUT_S -> stop pulse and latched disarm.

Before propellers spin (the same rules as the firmware's Timer1 interrupt and REQUEST
handler): `applied(t)` is what the pins carry -- the stop pulse when killed, stale or
disarmed, the maximum pulse only in the ESC calibration's high phase, armed the commanded
pulses under the spin-up ramp's ceiling (stop -> max over ramp_ms from the arming edge);
`kill()` latches until the next boot; `request()` runs the REQUEST codes of
docs/serial_protocol.md (a repeated request id is answered again, not run again) and
`status()` is the STATUS frame. `telemetry_sent(seq, t)` records each telemetry frame; a
command's `tel_seq` acknowledges one, and an ESC calibration ends (result 13) when the PC has
acknowledged no telemetry frame sent in the last ACK_TIMEOUT_S (it no longer sees the board).
"""
from . import calibration as C
from . import protocol as P

ESC_MIN_US = 1000
ESC_MAX_US = 2000
ESC_STOP_US = 1000
ESC_ARM_MAX_US = 1100
COMMS_TIMEOUT_S = 0.100
ACK_TIMEOUT_S = 0.100           # ESC calibration: no acknowledged telemetry for this long
TEL_HISTORY = 8                 # telemetry frames an acknowledgement is looked up in
RAMP_DEFAULT_MS = 1000
ESC_CAL_WINDOW_S = 60.0
ESC_CAL_HIGH_MAX_S = 30.0
ESC_CAL_LOW_S = 4.0
CAL_WINDOW_S = 1.0              # a gyro / level calibration collects 1 s of samples
# Stillness of the virtual sensor's measurements (the firmware checks raw LSB spreads):
GYRO_STILL_RAD_S = C.GYRO_STILL_LSB * C.GYRO_RAD_S_PER_LSB
TILT_STILL_RAD = C.ACCEL_STILL_LSB / C.ACCEL_LSB_PER_G


class FirmwareLogic:
    """Arming state, comms watchdog and ESC outputs [us] of one stand; times in seconds."""

    def __init__(self, now_s, imu_ok=True, record=None):
        """Boot: disarmed, stop pulse, no command seen yet; record: EEPROM bytes (or None)."""
        self.boot_s = now_s
        self.killed = False
        self.ever_armed = False
        self.armed_at_s = None
        self.ramp_ms = RAMP_DEFAULT_MS
        self.mode = P.MODE_FLIGHT
        self.mode_since_s = now_s
        self.cal_running = 0
        self._cal_samples = []
        self.req = (P.REQ_ID_NONE, 0, P.RES_OK)   # (id, code, result) of the last request
        self._tel_hist = [(None, now_s)] * TEL_HISTORY    # (SEQ, time) of telemetry sent
        self._tel_i = 0
        self.last_ack_s = now_s
        self.vbat_min_mv = 0
        self.vbat_mv = 0
        self.load_record(record)
        self.armed = False
        self.arm_ready = False
        self.imu_ok = imu_ok
        self.link_timeout = True
        self.wd_tripped = False
        self.cmd_seq = 0
        self.last_cmd_s = now_s - COMMS_TIMEOUT_S
        self.esc_us = (ESC_STOP_US,) * 4
        self.arm_delay_s = 0.0      # virtual board only: a slow board arms this long after
        self._edge_s = None         # the accepted edge (the real firmware arms at once)

    def _stop(self):
        self.armed = False
        self.esc_us = (ESC_STOP_US,) * 4

    def command(self, cmd, seq, now_s):
        """Apply one valid Command (as the firmware's handle_command)."""
        # A command ending a gap longer than the timeout (buffered while the loop stalled)
        # latches the trip first: it must not resume the motors without a new arm edge.
        self.check(now_s)
        self.ack(cmd.tel_seq)
        self.last_cmd_s = now_s
        self.link_timeout = False
        self.cmd_seq = seq
        if self.mode != P.MODE_FLIGHT:
            self.arm_ready = False       # ESC calibration: commands only keep the link alive
            return
        if not cmd.arm:
            self._stop()
            self.arm_ready = True
            self._edge_s = None
            return
        if not self.armed:
            low = all(u <= ESC_ARM_MAX_US for u in cmd.esc_us)
            battery_low = self.vbat_min_mv and self.vbat_mv < self.vbat_min_mv
            if not (self.arm_ready and self.imu_ok and low and not self.killed
                    and not self.cal_running and not battery_low):
                self.arm_ready = False
                return
            if self._arm_held(now_s):
                return
            self.armed = True
            self.ever_armed = True
            self.armed_at_s = now_s
            self.wd_tripped = False
        self.esc_us = tuple(min(max(int(u), ESC_MIN_US), ESC_MAX_US) for u in cmd.esc_us)

    def telemetry_sent(self, seq, now_s):
        """Record that the telemetry frame with SEQ `seq` was sent at now_s."""
        self._tel_hist[self._tel_i] = (seq & 0xFF, now_s)
        self._tel_i = (self._tel_i + 1) % TEL_HISTORY

    def ack(self, tel_seq):
        """Take a command's telemetry ack: the newest send time of a frame with that SEQ."""
        for seq, t in self._tel_hist:
            if seq == tel_seq and t > self.last_ack_s:
                self.last_ack_s = t

    def deadline_s(self):
        """Return the time at which the comms watchdog fires if no command arrives."""
        return self.last_cmd_s + COMMS_TIMEOUT_S

    def check(self, now_s):
        """Run the comms watchdog; return True when it just disarmed the motors."""
        if now_s - self.last_cmd_s <= COMMS_TIMEOUT_S:
            return False
        self.link_timeout = True
        self.arm_ready = False
        self._end_mode(12)
        if self.armed:
            self.wd_tripped = True
            self._stop()
            return True
        return False

    def _arm_held(self, now_s):
        """Return True while a slow board (arm_delay_s) still holds an accepted arming edge."""
        if self.arm_delay_s <= 0.0:
            return False
        if self._edge_s is None:
            self._edge_s = now_s
        return now_s - self._edge_s < self.arm_delay_s

    def flags(self):
        """Return the telemetry status flags."""
        return ((P.FLAG_ARMED if self.armed else 0) | (P.FLAG_IMU_OK if self.imu_ok else 0)
                | (P.FLAG_LINK_TIMEOUT if self.link_timeout else 0)
                | (P.FLAG_WD_TRIPPED if self.wd_tripped else 0)
                | (P.FLAG_KILLED if self.killed else 0)
                | (P.FLAG_ESC_CAL if self.mode != P.MODE_FLIGHT else 0)
                | (P.FLAG_IMU_CAL if self.cal_stored else 0))

    # ---- what the pins carry -------------------------------------------------------------
    def snapshot(self):
        """Return the output state as the pulse interrupt reads it (for applied_at)."""
        out = 'stop'
        if self.mode == P.MODE_ESC_CAL_HIGH:
            out = 'cal_high'
        elif self.armed:
            out = 'armed'
        return (out, self.esc_us, self.armed_at_s, self.ramp_ms * 1e-3, self.killed,
                self.last_cmd_s)

    def applied(self, now_s):
        """Return the four pulses [us] the pins carry at now_s."""
        return applied_at(self.snapshot(), now_s)

    def ramp_end_s(self):
        """Return when the spin-up ceiling reaches the max pulse (None when disarmed)."""
        return None if not self.armed else self.armed_at_s + self.ramp_ms * 1e-3

    def kill(self, now_s):
        """Pull the kill input to ground: stop pulse, disarmed, latched until boot."""
        self.killed = True
        self._stop()
        self._end_mode(9)

    # ---- modes, requests and STATUS --------------------------------------------------------
    def _end_mode(self, result):
        if self.mode != P.MODE_FLIGHT:
            self.mode = P.MODE_FLIGHT
            self._stop()
            rid, code, _ = self.req
            if code in (P.REQ_ESC_CAL_START, P.REQ_ESC_CAL_LOW):
                self.req = (rid, code, result)
            return True
        return False

    def update(self, now_s):
        """Run the mode timers (as the firmware's modes_update); True when STATUS changed."""
        if self.killed and self.armed:
            self._stop()
        if self.mode != P.MODE_FLIGHT and now_s - self.last_ack_s > ACK_TIMEOUT_S:
            return self._end_mode(P.RES_NO_TELEMETRY)
        if self.mode == P.MODE_ESC_CAL_HIGH and now_s - self.mode_since_s > ESC_CAL_HIGH_MAX_S:
            return self._end_mode(12)
        if self.mode == P.MODE_ESC_CAL_LOW and now_s - self.mode_since_s > ESC_CAL_LOW_S:
            return self._end_mode(P.RES_OK)
        return False

    def request(self, req, now_s):
        """Handle one REQUEST (as the firmware's handle_request); return its result code."""
        if req.req_id != P.REQ_ID_NONE and req.req_id == self.req[0]:
            return self.req[2]          # a resend: answered again, not run again
        code = req.code
        if P.REQ_ESC_CAL_START <= code <= P.REQ_ESC_CAL_ABORT:
            res = self._request_esc_cal(req, now_s)
        elif P.REQ_GYRO_CAL <= code <= P.REQ_CLEAR_CAL:
            res = self._request_imu(req, now_s)
        elif code == P.REQ_RAMP_MS:
            res = (7 if not P.RAMP_MIN_MS <= req.value <= P.RAMP_MAX_MS
                   else 2 if self.armed else P.RES_OK)
            if res == P.RES_OK:
                self.ramp_ms = req.value
        elif code == P.REQ_BATTERY:
            self.vbat_min_mv, res = req.value, P.RES_OK
        else:
            res = P.RES_OK if code == P.REQ_STATUS else 255
        self.req = (req.req_id, code, res)
        return res

    def _request_esc_cal(self, req, now_s):
        if req.code == P.REQ_ESC_CAL_START:
            for refused, res in ((req.arg != P.PROPS_OFF, 4), (self.armed or self.ever_armed, 2),
                                 (self.killed, 9),
                                 (now_s - self.boot_s > ESC_CAL_WINDOW_S, 3),
                                 (self.link_timeout, 10),
                                 (self.mode != P.MODE_FLIGHT or self.cal_running, 8)):
                if refused:
                    return res
            self.mode, self.mode_since_s = P.MODE_ESC_CAL_HIGH, now_s
            self.last_ack_s = now_s     # the PC that asked saw the board just now
            return P.RES_BUSY
        if req.code == P.REQ_ESC_CAL_LOW:
            if self.mode != P.MODE_ESC_CAL_HIGH:
                return 8
            self.mode, self.mode_since_s = P.MODE_ESC_CAL_LOW, now_s
            return P.RES_BUSY
        if self.mode == P.MODE_FLIGHT:
            return 8
        self.mode = P.MODE_FLIGHT
        self._stop()
        return P.RES_OK

    def _request_imu(self, req, now_s):
        if self.armed:
            return 2
        if self.cal_running or self.mode != P.MODE_FLIGHT:
            return 8
        if req.code == P.REQ_CLEAR_CAL:
            self.load_record(None)
            self.record_dirty = True
            return P.RES_OK
        if req.code == P.REQ_ORIENTATION:
            if req.arg >= C.ORIENTATIONS:
                return 7
            self.orientation, self.trim, self.valid = req.arg, (0.0, 0.0), self.valid & ~2
            return self._save()
        if not self.imu_ok:
            return 6
        self.cal_running, self._cal_samples, self._cal_t0 = req.code, [], now_s
        return P.RES_BUSY

    def imu_sample(self, attitude, rates, now_s):
        """
        Feed one raw measurement (roll, pitch, yaw [rad], p, q, r [rad/s]) to a calibration.

        Returns True when a calibration just ended (its result is in self.req).
        """
        if not self.cal_running:
            return False
        self._cal_samples.append((attitude[0], attitude[1]) + tuple(rates))
        if now_s - self._cal_t0 < CAL_WINDOW_S:
            return False
        kind, self.cal_running = self.cal_running, 0
        cols = list(zip(*self._cal_samples))
        # The firmware compares raw sample spreads; the virtual sensor's white noise (the
        # plant's sensor.rate_noise_std, ~1 deg/s) is far above an MPU6050's, so here the
        # spreads are of 0.2 s block means: motion moves them, white noise averages out.
        k = max(1, len(cols[0]) // 5)

        def spread(c):
            means = [sum(c[i:i + k]) / len(c[i:i + k]) for i in range(0, len(c), k)]
            return max(means) - min(means)
        still = (all(spread(c) <= TILT_STILL_RAD for c in cols[:2])
                 and all(spread(c) <= GYRO_STILL_RAD_S for c in cols[2:]))
        rid, code, _ = self.req
        if not still:
            res = 5
        else:
            mean = [sum(c) / len(c) for c in cols]
            if kind == P.REQ_GYRO_CAL:
                self.gyro_bias, self.valid = tuple(mean[2:]), self.valid | 1
            else:
                self.trim, self.valid = (mean[0], mean[1]), self.valid | 2
            res = self._save()
        self.req = (rid, code, res)
        return True

    def correct(self, attitude, rates):
        """Return the measurement with the calibration in use (bias, level trim) removed."""
        rates = tuple(r - b for r, b in zip(rates, self.gyro_bias))
        if self.valid & 2:
            attitude = (attitude[0] - self.trim[0], attitude[1] - self.trim[1], attitude[2])
        return attitude, rates

    def load_record(self, record):
        """Use a stored EEPROM record (16 bytes) or none; sets the calibration flags."""
        status, rec = C.unpack(record) if record else (C.EMPTY, None)
        self.cal_stored = status == C.OK
        self.cal_corrupt = status in (C.BAD_CRC, C.BAD_VERSION)
        self.orientation, self.valid = (rec['orientation'], rec['valid']) if rec else (0, 0)
        lsb = C.GYRO_RAD_S_PER_LSB
        self.gyro_bias = tuple(b * lsb for b in rec['gyro_bias']) if rec and rec['valid'] & 1 \
            else (0.0, 0.0, 0.0)
        self.trim = tuple(t * 1e-4 for t in rec['trim']) if rec else (0.0, 0.0)
        self.record_dirty = False

    def record(self):
        """Return the EEPROM record bytes of the calibration in use."""
        lsb = C.GYRO_RAD_S_PER_LSB
        return C.pack(self.orientation, self.valid, tuple(round(b / lsb) for b in self.gyro_bias),
                      tuple(round(t * 1e4) for t in self.trim))

    def _save(self):
        self.cal_stored, self.cal_corrupt, self.record_dirty = True, False, True
        return P.RES_OK

    def status(self, now_s):
        """Return the STATUS message of the state at now_s."""
        ramping = self.armed and now_s < self.ramp_end_s()
        st = ((P.ST_KILLED if self.killed else 0) | (P.ST_CAL_STORED if self.cal_stored else 0)
              | (P.ST_CAL_CORRUPT if self.cal_corrupt else 0)
              | (P.ST_GYRO_CAL if self.valid & 1 else 0)
              | (P.ST_LEVEL_CAL if self.valid & 2 else 0)
              | (P.ST_RAMPING if ramping else 0) | (P.ST_EVER_ARMED if self.ever_armed else 0)
              | (P.ST_BATTERY if self.vbat_min_mv else 0))
        rid, code, res = self.req
        mode = P.MODE_IMU_CAL if self.cal_running else self.mode
        return P.Status(mode, st, rid, code, res, self.orientation, self.ramp_ms,
                        self.vbat_mv if self.vbat_min_mv else 0, self.vbat_min_mv,
                        self.gyro_bias, self.trim)


def applied_at(snapshot, t_s):
    """Return the pulses [us] of an output snapshot (FirmwareLogic.snapshot) at time t_s."""
    out, esc, armed_at, ramp_s, killed, last_cmd_s = snapshot
    if killed or out == 'stop' or t_s - last_cmd_s > COMMS_TIMEOUT_S:
        return (ESC_STOP_US,) * 4
    if out == 'cal_high':
        return (ESC_MAX_US,) * 4
    ceiling = ESC_STOP_US + (ESC_MAX_US - ESC_STOP_US) * max(t_s - armed_at, 0.0) / ramp_s
    return tuple(min(u, int(ceiling)) for u in esc)
