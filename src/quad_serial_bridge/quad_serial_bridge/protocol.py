"""
The stand's serial link protocol: framing, CRC-16 and the message types (pure).

Spec: docs/serial_protocol.md. Frame layout, all multi-byte fields little-endian::

    0xA5 0x5A | LEN | TYPE | SEQ | PAYLOAD (LEN bytes) | CRC16 (lo, hi)

The CRC is CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF, no reflection, xorout 0) over
LEN, TYPE, SEQ and PAYLOAD. The firmware's C codec (firmware/qproto.c) implements the same
bytes; both pass test_vectors.json. No rclpy import: the bridge, the virtual Arduino, the tests
and the benchmark all use this module.
"""
import binascii
from typing import NamedTuple
import math
import struct

SYNC = b'\xa5\x5a'
HEADER_LEN = 5          # sync (2) + len + type + seq
CRC_LEN = 2
OVERHEAD = HEADER_LEN + CRC_LEN
MAX_PAYLOAD = 32
PROTOCOL_VERSION = 3    # 2: STATUS, REQUEST, flags 5-7; 3: request ids, telemetry ack

TYPE_TELEMETRY = 0x01
TYPE_COMMAND = 0x02
TYPE_HELLO = 0x03
TYPE_STATUS = 0x04      # board -> PC at 5 Hz, after HELLO and after each REQUEST
TYPE_REQUEST = 0x05     # PC -> board: ESC / IMU calibration, spin-up ramp, battery floor
# PC -> simulator only, LEN 0: put the simulated stand back at its initial state (the
# graph's `~/reset` of the plant). The firmware ignores it like any unknown TYPE.
TYPE_SIM_RESET = 0x10

# Status flags of a telemetry frame.
FLAG_ARMED = 0x01
FLAG_IMU_OK = 0x02
FLAG_LINK_TIMEOUT = 0x04    # no valid command within the comms timeout (live)
FLAG_WD_TRIPPED = 0x08      # latched: the comms watchdog disarmed the motors since the last arm
FLAG_HW_RESET = 0x10        # the last reset was by the AVR hardware watchdog
FLAG_KILLED = 0x20          # latched: the hardware kill input (D2 to ground) until reset
FLAG_ESC_CAL = 0x40         # ESC throttle-range calibration running (not flight pulses)
FLAG_IMU_CAL = 0x80         # a stored IMU calibration (EEPROM, version and CRC ok) in use
# Flags of a command frame.
CMD_ARM = 0x01

# STATUS.mode
MODE_FLIGHT, MODE_ESC_CAL_HIGH, MODE_ESC_CAL_LOW, MODE_IMU_CAL = 0, 1, 2, 3
MODE_NAMES = {0: 'flight', 1: 'esc_cal_high', 2: 'esc_cal_low', 3: 'imu_cal'}
# STATUS.status bits
ST_KILLED = 0x01
ST_CAL_STORED = 0x02        # an EEPROM record with a valid version and CRC was loaded/saved
ST_CAL_CORRUPT = 0x04       # the EEPROM held a record with a bad CRC or version
ST_GYRO_CAL = 0x08          # gyro bias from a calibration (else measured at this boot)
ST_LEVEL_CAL = 0x10         # accelerometer level trim in use
ST_RAMPING = 0x20           # armed and the spin-up ramp still limits the pulses
ST_EVER_ARMED = 0x40        # armed since boot: ESC calibration is closed until a reset
ST_BATTERY = 0x80           # battery sense enabled (vbat_mv valid)
# REQUEST.code
REQ_STATUS = 0
REQ_ESC_CAL_START = 1       # arg must be PROPS_OFF
REQ_ESC_CAL_LOW = 2
REQ_ESC_CAL_ABORT = 3
REQ_GYRO_CAL = 4
REQ_LEVEL_CAL = 5
REQ_ORIENTATION = 6         # arg = 0..7
REQ_CLEAR_CAL = 7
REQ_RAMP_MS = 8             # value = RAMP_MIN_MS..RAMP_MAX_MS
REQ_BATTERY = 9             # value = arming floor [mV], 0 = off
REQ_ID_NONE = 0             # STATUS.req_id before any REQUEST; the PC never uses it
PROPS_OFF = 0xA5
RAMP_MIN_MS, RAMP_MAX_MS = 250, 5000
# STATUS.req_result, with the sentence a user reads
RES_OK, RES_BUSY, RES_NO_TELEMETRY = 0, 1, 13
RESULTS = {
    0: 'done',
    1: 'running',
    2: 'refused: the board is armed (or was armed since boot, for the ESC calibration: '
       'reset the board)',
    3: 'refused: the ESC calibration window (60 s after boot) is closed: reset the board '
       '(restart serial_bridge or press reset) and ask again',
    4: 'refused: the request does not say the propellers are off',
    5: 'refused: the stand moved during the calibration: hold it still and try again',
    6: 'refused: the IMU is not ok',
    7: 'refused: an argument is out of range',
    8: 'refused: not possible in the current mode',
    9: 'refused: the hardware kill input latched: release it and reset the board',
    10: 'refused: no valid command within 100 ms (the link keeps the comms watchdog fed)',
    11: 'failed: the EEPROM did not read back what was written',
    12: 'ended: timed out or the comms watchdog fired',
    13: 'ended: the PC stopped receiving telemetry (no fresh acknowledgement in 100 ms)',
    255: 'refused: unknown request',
}

ANGLE_LSB_RAD = 1e-4        # int16 -> +-3.2767 rad
RATE_LSB_RAD_S = 1e-3       # int16 -> +-32.767 rad/s

_TELEMETRY = struct.Struct('<I3h3hBB4H')
_COMMAND = struct.Struct('<4HBB')
_HELLO = struct.Struct('<BBBBH')
_STATUS = struct.Struct('<BBHBBBHHH3h2h')
_REQUEST = struct.Struct('<BBHH')
PAYLOAD_LEN = {TYPE_TELEMETRY: _TELEMETRY.size, TYPE_COMMAND: _COMMAND.size,
               TYPE_HELLO: _HELLO.size, TYPE_STATUS: _STATUS.size,
               TYPE_REQUEST: _REQUEST.size, TYPE_SIM_RESET: 0}


def _crc_table():
    table = []
    for byte in range(256):
        crc = byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ 0x1021) if crc & 0x8000 else (crc << 1)
        table.append(crc & 0xFFFF)
    return tuple(table)


_CRC_TABLE = _crc_table()


def crc16(data, crc=0xFFFF):
    """
    Return the CRC-16/CCITT-FALSE of the bytes `data` (0x29B1 for b'123456789').

    binascii.crc_hqx is the same polynomial, unreflected, with the initial value given.
    """
    return binascii.crc_hqx(data, crc)


def crc16_table(data, crc=0xFFFF):
    """Return the CRC-16/CCITT-FALSE of `data` from the table, the reference for crc16."""
    table = _CRC_TABLE
    for byte in data:
        crc = ((crc << 8) & 0xFFFF) ^ table[((crc >> 8) ^ byte) & 0xFF]
    return crc


class Telemetry(NamedTuple):
    """Arduino -> PC at 50 Hz: attitude [rad], body rates [rad/s], flags, time, outputs [us]."""

    t_us: int
    roll: float
    pitch: float
    yaw: float
    p: float
    q: float
    r: float
    flags: int
    cmd_seq: int            # SEQ of the last valid command the firmware applied
    esc_us: tuple           # the four pulse widths being output [us]

    @property
    def armed(self):
        """Return True when the firmware reports the motors armed."""
        return bool(self.flags & FLAG_ARMED)

    @property
    def imu_ok(self):
        """Return True when the firmware's last IMU read succeeded."""
        return bool(self.flags & FLAG_IMU_OK)


class Command(NamedTuple):
    """PC -> Arduino: four ESC pulse widths [us] (motor order of Eqs. 3-6) and the arm flag."""

    esc_us: tuple
    arm: bool
    tel_seq: int = 0        # SEQ of the last telemetry frame the PC received (the ack)


class Hello(NamedTuple):
    """Arduino -> PC once at boot: protocol and firmware version, reset cause, loop rate."""

    protocol: int
    fw_major: int
    fw_minor: int
    reset_flags: int        # the AVR's MCUSR at boot (bit 3 = watchdog reset)
    telemetry_hz: int


class Status(NamedTuple):
    """Board -> PC: mode, calibration and safety state, the last request's result."""

    mode: int               # MODE_*
    status: int             # ST_* bits
    req_id: int             # id of the last REQUEST handled (16 bit, the PC's own counter)
    req_code: int
    req_result: int         # RES_* (see RESULTS)
    orientation: int        # IMU mounting 0..7 (docs/stand_setup.md)
    ramp_ms: int            # spin-up ramp: stop -> max pulse ceiling [ms]
    vbat_mv: int            # battery voltage [mV], 0 without battery sense
    vbat_min_mv: int        # the arming floor the board applies [mV], 0 = off
    gyro_bias: tuple        # gyro bias in use, sensor axes [rad/s]
    trim: tuple             # level trim roll, pitch [rad]


class Request(NamedTuple):
    """PC -> board: one REQ_* code with an 8-bit argument, a 16-bit value and its id."""

    code: int
    arg: int = 0
    value: int = 0
    req_id: int = 0         # echoed by the STATUS answering it; a repeated id is not re-run


class Frame(NamedTuple):
    """One frame with a valid CRC: message type, sequence number and raw payload."""

    type: int
    seq: int
    payload: bytes


def _q(value, scale):
    """Quantise a float to int16 counts (value * scale), saturating; NaN -> 0."""
    try:
        n = round(value * scale)
    except (ValueError, OverflowError):
        return 0 if value != value else (32767 if value > 0 else -32768)
    return -32768 if n < -32768 else (32767 if n > 32767 else n)


def _u16(value):
    return max(0, min(0xFFFF, int(value)))


# Precompiled per-type layouts (speed: one pack/unpack per frame, no per-field Python code).
# A frame of a fixed type is  SYNC LEN TYPE | SEQ PAYLOAD | CRC: the CRC of the constant
# LEN TYPE prefix is computed once, so only SEQ + payload go through crc_hqx per frame.
_CRC = struct.Struct('<H')
_TEL_BODY = struct.Struct('<BI3h3hBB4H')        # SEQ + telemetry payload
_CMD_BODY = struct.Struct('<B4HBB')             # SEQ + command payload
_HEAD = {t: bytes((0xA5, 0x5A, n, t)) for t, n in PAYLOAD_LEN.items()}
_HEAD_CRC = {t: binascii.crc_hqx(h[2:], 0xFFFF) for t, h in _HEAD.items()}
_TEL_HEAD, _TEL_CRC0 = _HEAD[TYPE_TELEMETRY], _HEAD_CRC[TYPE_TELEMETRY]
_CMD_HEAD, _CMD_CRC0 = _HEAD[TYPE_COMMAND], _HEAD_CRC[TYPE_COMMAND]
_PACK_ERRORS = (struct.error, ValueError, OverflowError, TypeError)
_tuple_new = tuple.__new__
_crc_hqx = binascii.crc_hqx


def encode_frame(msg_type, seq, payload):
    """Return the bytes of one frame; payload at most MAX_PAYLOAD bytes, seq taken mod 256."""
    if len(payload) > MAX_PAYLOAD:
        raise ValueError(f'payload of {len(payload)} bytes exceeds the {MAX_PAYLOAD}-byte limit.')
    body = bytes((len(payload), msg_type & 0xFF, seq & 0xFF)) + bytes(payload)
    return SYNC + body + _CRC.pack(_crc_hqx(body, 0xFFFF))


def telemetry_payload(msg):
    """Return the 26-byte payload of a Telemetry (angles in 1e-4 rad, rates in 1e-3 rad/s)."""
    return _TELEMETRY.pack(
        int(msg.t_us) & 0xFFFFFFFF,
        _q(msg.roll, 1e4), _q(msg.pitch, 1e4), _q(msg.yaw, 1e4),
        _q(msg.p, 1e3), _q(msg.q, 1e3), _q(msg.r, 1e3),
        msg.flags & 0xFF, msg.cmd_seq & 0xFF, *(_u16(u) for u in msg.esc_us))


def command_payload(msg):
    """Return the 10-byte payload of a Command (pulse widths rounded to whole us)."""
    widths = [_u16(round(u)) if math.isfinite(u) else 0 for u in msg.esc_us]
    return _COMMAND.pack(*widths, CMD_ARM if msg.arm else 0, msg.tel_seq & 0xFF)


def hello_payload(msg):
    """Return the 6-byte payload of a Hello."""
    return _HELLO.pack(msg.protocol, msg.fw_major, msg.fw_minor, msg.reset_flags,
                       msg.telemetry_hz)


def status_payload(msg):
    """Return the 23-byte payload of a Status (bias in 1e-4 rad/s, trim in 1e-4 rad)."""
    return _STATUS.pack(msg.mode & 0xFF, msg.status & 0xFF, msg.req_id & 0xFFFF,
                        msg.req_code & 0xFF, msg.req_result & 0xFF, msg.orientation & 0xFF,
                        _u16(msg.ramp_ms), _u16(msg.vbat_mv), _u16(msg.vbat_min_mv),
                        *(_q(b, 1e4) for b in msg.gyro_bias), *(_q(t, 1e4) for t in msg.trim))


def request_payload(msg):
    """Return the 6-byte payload of a Request."""
    return _REQUEST.pack(msg.code & 0xFF, msg.arg & 0xFF, _u16(msg.value), msg.req_id & 0xFFFF)


def _encode_telemetry(msg, seq):
    """
    Return a telemetry frame: one pack of SEQ + payload, one crc_hqx.

    Fast path for in-range values (ints for t_us and esc_us, finite angles and rates inside
    the int16 ranges); anything struct refuses (saturation, NaN, floats for an integer
    field) falls back to the checked telemetry_payload, so the bytes are always the same.
    """
    t_us, roll, pitch, yaw, p, q, r, flags, cmd_seq, esc = msg
    try:
        e1, e2, e3, e4 = esc
        body = _TEL_BODY.pack(seq & 0xFF, t_us & 0xFFFFFFFF, round(roll * 1e4),
                              round(pitch * 1e4), round(yaw * 1e4), round(p * 1e3),
                              round(q * 1e3), round(r * 1e3), flags & 0xFF, cmd_seq & 0xFF,
                              e1, e2, e3, e4)
    except _PACK_ERRORS:
        body = bytes((seq & 0xFF,)) + telemetry_payload(msg)
    return b''.join((_TEL_HEAD, body, _CRC.pack(_crc_hqx(body, _TEL_CRC0))))


def _encode_command(msg, seq):
    """Return a command frame (fast path as _encode_telemetry, fallback command_payload)."""
    esc, arm, ack = msg
    try:
        e1, e2, e3, e4 = esc
        body = _CMD_BODY.pack(seq & 0xFF, round(e1), round(e2), round(e3), round(e4),
                              CMD_ARM if arm else 0, ack & 0xFF)
    except _PACK_ERRORS:
        body = bytes((seq & 0xFF,)) + command_payload(msg)
    return b''.join((_CMD_HEAD, body, _CRC.pack(_crc_hqx(body, _CMD_CRC0))))


def sim_reset_frame(seq):
    """Return the SIM_RESET frame (no payload) with sequence number `seq`."""
    return encode_frame(TYPE_SIM_RESET, seq, b'')


def encode(msg, seq):
    """Return the frame bytes of a Telemetry, Command or Hello with sequence number `seq`."""
    cls = type(msg)
    if cls is Telemetry:
        return _encode_telemetry(msg, seq)
    if cls is Command:
        return _encode_command(msg, seq)
    if isinstance(msg, Telemetry):
        return encode_frame(TYPE_TELEMETRY, seq, telemetry_payload(msg))
    if isinstance(msg, Command):
        return encode_frame(TYPE_COMMAND, seq, command_payload(msg))
    if isinstance(msg, Hello):
        return encode_frame(TYPE_HELLO, seq, hello_payload(msg))
    if isinstance(msg, Status):
        return encode_frame(TYPE_STATUS, seq, status_payload(msg))
    if isinstance(msg, Request):
        return encode_frame(TYPE_REQUEST, seq, request_payload(msg))
    raise TypeError(f'cannot encode a {type(msg).__name__}: expected Telemetry, Command, Hello, '
                    'Status or Request.')


_TEL_UNPACK = _TELEMETRY.unpack
_CMD_UNPACK = _COMMAND.unpack
_TEL_LEN = _TELEMETRY.size
_CMD_LEN = _COMMAND.size


def decode(frame):
    """Return the message of a Frame, or None when its type is unknown or its length wrong."""
    msg_type, _, payload = frame
    n = len(payload)
    if msg_type == TYPE_TELEMETRY and n == _TEL_LEN:
        t, ro, pi, ya, p, q, r, flags, cseq, e1, e2, e3, e4 = _TEL_UNPACK(payload)
        return _tuple_new(Telemetry, (t, ro * ANGLE_LSB_RAD, pi * ANGLE_LSB_RAD,
                                      ya * ANGLE_LSB_RAD, p * RATE_LSB_RAD_S,
                                      q * RATE_LSB_RAD_S, r * RATE_LSB_RAD_S, flags, cseq,
                                      (e1, e2, e3, e4)))
    if msg_type == TYPE_COMMAND and n == _CMD_LEN:
        e1, e2, e3, e4, flags, ack = _CMD_UNPACK(payload)
        return _tuple_new(Command, ((e1, e2, e3, e4), bool(flags & CMD_ARM), ack))
    if msg_type == TYPE_HELLO and n == _HELLO.size:
        return _tuple_new(Hello, _HELLO.unpack(payload))
    if msg_type == TYPE_STATUS and n == _STATUS.size:
        f = _STATUS.unpack(payload)
        return Status(*f[:9], tuple(v * 1e-4 for v in f[9:12]), tuple(v * 1e-4 for v in f[12:]))
    if msg_type == TYPE_REQUEST and n == _REQUEST.size:
        return Request(*_REQUEST.unpack(payload))
    return None


class Parser:
    """
    Streaming frame parser that resynchronises after garbage; never raises on input bytes.

    feed(data) returns the frames completed by `data`, in order. A candidate frame whose CRC
    fails costs one byte (the scan restarts just after its sync), so a valid frame that starts
    inside garbage or inside a corrupted frame is still found. Counters: frames_ok, crc_errors,
    bad_length (LEN above MAX_PAYLOAD), bytes_skipped (bytes outside any valid frame).
    The scan walks an index over the bytes (no per-byte Python loop, no buffer shifting); only
    an incomplete tail is kept between calls.
    """

    def __init__(self):
        """Start with an empty buffer and zero counters."""
        self._buf = b''
        self.frames_ok = 0
        self.crc_errors = 0
        self.bad_length = 0
        self.bytes_skipped = 0

    def reset(self):
        """Drop any partial frame (e.g. after the port was reopened); counters are kept."""
        self._buf = b''

    def feed(self, data):
        """Add received bytes; return the list of complete frames with a valid CRC."""
        if self._buf:
            data = self._buf + data
        elif type(data) is not bytes:
            data = bytes(data)
        n = len(data)
        frames = []
        i = 0
        # Fast path: the usual read starts with complete valid frames, back to back.
        while n - i >= OVERHEAD and data[i] == 0xA5 and data[i + 1] == 0x5A:
            length = data[i + 2]
            end = i + OVERHEAD + length
            if length > MAX_PAYLOAD or end > n or \
                    _crc_hqx(data[i + 2:end - 2], 0xFFFF) != data[end - 2] | (data[end - 1] << 8):
                break       # not a clean frame: the general scan below decides
            frames.append(_tuple_new(Frame, (data[i + 3], data[i + 4],
                                             data[i + HEADER_LEN:end - 2])))
            i = end
        if i == n:
            self._buf = b''
            self.frames_ok += len(frames)
            return frames
        find = data.find
        skipped = 0
        while True:
            start = find(SYNC, i)
            if start < 0:
                # Keep a trailing first sync byte: its second byte may come next.
                keep = 1 if n > i and data[n - 1] == 0xA5 else 0
                skipped += n - keep - i
                self._buf = data[n - keep:] if keep else b''
                break
            skipped += start - i
            i = start
            if n - i < HEADER_LEN:
                self._buf = data[i:]
                break
            length = data[i + 2]
            if length > MAX_PAYLOAD:
                self.bad_length += 1
                skipped += 1
                i += 1
                continue
            end = i + HEADER_LEN + length + CRC_LEN
            if n < end:
                self._buf = data[i:]
                break
            if _crc_hqx(data[i + 2:end - 2], 0xFFFF) != data[end - 2] | (data[end - 1] << 8):
                self.crc_errors += 1
                skipped += 1
                i += 1
                continue
            frames.append(_tuple_new(Frame, (data[i + 3], data[i + 4],
                                             data[i + HEADER_LEN:end - 2])))
            i = end
        self.frames_ok += len(frames)
        self.bytes_skipped += skipped
        return frames


class SequenceCounter:
    """Count frames lost between consecutive 8-bit sequence numbers of one direction."""

    def __init__(self):
        """Start without a previous sequence number."""
        self.last = None
        self.gaps = 0
        self.lost = 0

    def reset(self):
        """Forget the previous number (the firmware rebooted or the port was reopened)."""
        self.last = None

    def update(self, seq):
        """Record `seq`; return how many frames were skipped since the previous one."""
        lost = 0 if self.last is None else (seq - self.last - 1) & 0xFF
        self.last = seq
        if lost:
            self.gaps += 1
            self.lost += lost
        return lost


class BoardClock:
    """The board's time of telemetry frames: their 32-bit t_us [us], unwrapped, as [ns]."""

    def __init__(self):
        """Start before the first frame."""
        self.last, self.wraps = None, 0

    def stamp_ns(self, t_us):
        """Return the board's time [ns] of a frame with this t_us (counting the wraps so far)."""
        if self.last is not None and t_us < self.last - (1 << 31):
            self.wraps += 1
        self.last = t_us
        return ((self.wraps << 32) + t_us) * 1000


def frame_len(msg_type):
    """Return the on-wire length [bytes] of a frame of `msg_type`."""
    return OVERHEAD + PAYLOAD_LEN[msg_type]


def link_utilisation(rate_hz=50.0, baud=115200, bits_per_byte=10):
    """
    Return the fraction of one direction's capacity used by telemetry + command at `rate_hz`.

    Both directions are summed and divided by one direction's capacity (8N1: 10 bits a byte),
    the conservative figure; each direction alone uses less.
    """
    per_cycle = frame_len(TYPE_TELEMETRY) + frame_len(TYPE_COMMAND)
    return per_cycle * bits_per_byte * rate_hz / baud
