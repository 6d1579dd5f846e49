"""
The stand's serial link protocol: framing, CRC-16 and the three message types (pure).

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
PROTOCOL_VERSION = 1

TYPE_TELEMETRY = 0x01
TYPE_COMMAND = 0x02
TYPE_HELLO = 0x03

# Status flags of a telemetry frame.
FLAG_ARMED = 0x01
FLAG_IMU_OK = 0x02
FLAG_LINK_TIMEOUT = 0x04    # no valid command within the comms timeout (live)
FLAG_WD_TRIPPED = 0x08      # latched: the comms watchdog disarmed the motors since the last arm
FLAG_HW_RESET = 0x10        # the last reset was by the AVR hardware watchdog
# Flags of a command frame.
CMD_ARM = 0x01

ANGLE_LSB_RAD = 1e-4        # int16 -> +-3.2767 rad
RATE_LSB_RAD_S = 1e-3       # int16 -> +-32.767 rad/s

_TELEMETRY = struct.Struct('<I3h3hBB4H')
_COMMAND = struct.Struct('<4HB')
_HELLO = struct.Struct('<BBBBH')
PAYLOAD_LEN = {TYPE_TELEMETRY: _TELEMETRY.size, TYPE_COMMAND: _COMMAND.size,
               TYPE_HELLO: _HELLO.size}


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


class Hello(NamedTuple):
    """Arduino -> PC once at boot: protocol and firmware version, reset cause, loop rate."""

    protocol: int
    fw_major: int
    fw_minor: int
    reset_flags: int        # the AVR's MCUSR at boot (bit 3 = watchdog reset)
    telemetry_hz: int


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


def encode_frame(msg_type, seq, payload):
    """Return the bytes of one frame; payload at most MAX_PAYLOAD bytes, seq taken mod 256."""
    if len(payload) > MAX_PAYLOAD:
        raise ValueError(f'payload of {len(payload)} bytes exceeds the {MAX_PAYLOAD}-byte limit.')
    body = bytes((len(payload), msg_type & 0xFF, seq & 0xFF)) + bytes(payload)
    return SYNC + body + struct.pack('<H', crc16(body))


def telemetry_payload(msg):
    """Return the 26-byte payload of a Telemetry (angles in 1e-4 rad, rates in 1e-3 rad/s)."""
    return _TELEMETRY.pack(
        int(msg.t_us) & 0xFFFFFFFF,
        _q(msg.roll, 1e4), _q(msg.pitch, 1e4), _q(msg.yaw, 1e4),
        _q(msg.p, 1e3), _q(msg.q, 1e3), _q(msg.r, 1e3),
        msg.flags & 0xFF, msg.cmd_seq & 0xFF, *(_u16(u) for u in msg.esc_us))


def command_payload(msg):
    """Return the 9-byte payload of a Command (pulse widths rounded to whole us)."""
    widths = [_u16(round(u)) if math.isfinite(u) else 0 for u in msg.esc_us]
    return _COMMAND.pack(*widths, CMD_ARM if msg.arm else 0)


def hello_payload(msg):
    """Return the 6-byte payload of a Hello."""
    return _HELLO.pack(msg.protocol, msg.fw_major, msg.fw_minor, msg.reset_flags,
                       msg.telemetry_hz)


def encode(msg, seq):
    """Return the frame bytes of a Telemetry, Command or Hello with sequence number `seq`."""
    if isinstance(msg, Telemetry):
        return encode_frame(TYPE_TELEMETRY, seq, telemetry_payload(msg))
    if isinstance(msg, Command):
        return encode_frame(TYPE_COMMAND, seq, command_payload(msg))
    if isinstance(msg, Hello):
        return encode_frame(TYPE_HELLO, seq, hello_payload(msg))
    raise TypeError(f'cannot encode a {type(msg).__name__}: expected Telemetry, Command or Hello.')


def decode(frame):
    """Return the message of a Frame, or None when its type is unknown or its length wrong."""
    if PAYLOAD_LEN.get(frame.type) != len(frame.payload):
        return None
    if frame.type == TYPE_TELEMETRY:
        t, ro, pi, ya, p, q, r, flags, cseq, *esc = _TELEMETRY.unpack(frame.payload)
        return Telemetry(t, ro * ANGLE_LSB_RAD, pi * ANGLE_LSB_RAD, ya * ANGLE_LSB_RAD,
                         p * RATE_LSB_RAD_S, q * RATE_LSB_RAD_S, r * RATE_LSB_RAD_S,
                         flags, cseq, tuple(esc))
    if frame.type == TYPE_COMMAND:
        *esc, flags = _COMMAND.unpack(frame.payload)
        return Command(tuple(esc), bool(flags & CMD_ARM))
    return Hello(*_HELLO.unpack(frame.payload))


class Parser:
    """
    Streaming frame parser that resynchronises after garbage; never raises on input bytes.

    feed(data) returns the frames completed by `data`, in order. A candidate frame whose CRC
    fails costs one byte (the scan restarts just after its sync), so a valid frame that starts
    inside garbage or inside a corrupted frame is still found. Counters: frames_ok, crc_errors,
    bad_length (LEN above MAX_PAYLOAD), bytes_skipped (bytes outside any valid frame).
    """

    def __init__(self):
        """Start with an empty buffer and zero counters."""
        self._buf = bytearray()
        self.frames_ok = 0
        self.crc_errors = 0
        self.bad_length = 0
        self.bytes_skipped = 0

    def reset(self):
        """Drop any partial frame (e.g. after the port was reopened); counters are kept."""
        self._buf.clear()

    def feed(self, data):
        """Add received bytes; return the list of complete frames with a valid CRC."""
        buf = self._buf
        buf += data
        frames = []
        while True:
            start = buf.find(SYNC)
            if start < 0:
                keep = 1 if buf[-1:] == SYNC[:1] else 0
                self.bytes_skipped += len(buf) - keep
                del buf[:len(buf) - keep]
                return frames
            if start:
                self.bytes_skipped += start
                del buf[:start]
            if len(buf) < HEADER_LEN:
                return frames
            length = buf[2]
            if length > MAX_PAYLOAD:
                self.bad_length += 1
                self._skip(1)
                continue
            end = HEADER_LEN + length + CRC_LEN
            if len(buf) < end:
                return frames
            crc = buf[end - 2] | (buf[end - 1] << 8)
            if crc16(buf[2:end - 2]) != crc:
                self.crc_errors += 1
                self._skip(1)
                continue
            frames.append(Frame(buf[3], buf[4], bytes(buf[HEADER_LEN:end - 2])))
            self.frames_ok += 1
            del buf[:end]

    def _skip(self, n):
        self.bytes_skipped += n
        del self._buf[:n]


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
