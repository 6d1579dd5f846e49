"""
The firmware's IMU calibration in Python (pure): EEPROM record, mounting orientation, stillness.

Mirrors firmware/quad_stand/qcal.c byte for byte (test_calibration.py compiles the C file for
the host and compares), so the virtual Arduino stores, refuses and rotates like the board.

EEPROM record (16 bytes at address 0, little-endian): magic 0x51, version 1, orientation,
valid bits (1 gyro, 2 level), gyro bias x, y, z [LSB, sensor axes, int16], level trim roll,
pitch [1e-4 rad, int16], CRC-16/CCITT-FALSE of the first 14 bytes. An erased EEPROM (0xFF) is
"no calibration"; a wrong magic or CRC, or an unknown version, is "corrupt" and ignored.
Orientation: bit 2 = the sensor upside down (180 deg about X, applied first), bits 0-1 = the
sensor's X axis turned 0/90/180/270 deg to the left about Z.
"""
import math
import struct

from . import protocol as P

MAGIC = 0x51
VERSION = 1
RECORD_LEN = 16
VALID_GYRO, VALID_LEVEL = 0x01, 0x02
ORIENTATIONS = 8
OK, EMPTY, BAD_VERSION, BAD_CRC = 0, 1, 2, 3
GYRO_STILL_LSB = 200            # stillness: gyro spread <= 3 deg/s on every axis
ACCEL_STILL_LSB = 400           # and accelerometer spread <= 0.05 g
GYRO_RAD_S_PER_LSB = math.pi / 180.0 / 65.5
ACCEL_LSB_PER_G = 8192.0
ORIENTATION_NAMES = ('x_forward', 'x_left', 'x_backward', 'x_right', 'x_forward_upside_down',
                     'x_left_upside_down', 'x_backward_upside_down', 'x_right_upside_down')

_BODY = struct.Struct('<BBBB3h2h')


def pack(orientation, valid, gyro_bias, trim):
    """Return the 16 record bytes: gyro_bias [LSB] x3, trim [1e-4 rad] x2 (ints)."""
    body = _BODY.pack(MAGIC, VERSION, orientation, valid, *gyro_bias, *trim)
    return body + struct.pack('<H', P.crc16(body))


def unpack(data):
    """Return (status, record dict or None) of 16 EEPROM bytes; status OK/EMPTY/BAD_*."""
    data = bytes(data[:RECORD_LEN])
    if data[0] == 0xFF and data[1] == 0xFF:
        return EMPTY, None
    if (len(data) < RECORD_LEN or data[0] != MAGIC
            or struct.unpack('<H', data[14:16])[0] != P.crc16(data[:14])):
        return BAD_CRC, None
    if data[1] != VERSION or data[2] >= ORIENTATIONS:
        return BAD_VERSION, None
    _, _, orientation, valid, bx, by, bz, tr, tp = _BODY.unpack(data[:14])
    return OK, {'orientation': orientation, 'valid': valid, 'gyro_bias': (bx, by, bz),
                'trim': (tr, tp)}


def _neg(v):
    return 32767 if v == -32768 else -v


def orient(orientation, v):
    """Return the sensor-axis vector v (3 ints [LSB]) in the stand's body axes."""
    x, y, z = v
    if orientation & 4:
        y, z = _neg(y), _neg(z)
    turn = orientation & 3
    if turn == 1:
        x, y = _neg(y), x
    elif turn == 2:
        x, y = _neg(x), _neg(y)
    elif turn == 3:
        x, y = y, _neg(x)
    return x, y, z


def tilt(acc):
    """Return (roll, pitch) [rad] of gravity measured as acc (body axes, any unit)."""
    ax, ay, az = acc
    return math.atan2(ay, az), math.atan2(-ax, math.sqrt(ay * ay + az * az))


class Stillness:
    """Spread and mean of accel and gyro samples over a calibration window (qc_still)."""

    def __init__(self):
        """Start an empty window."""
        self.samples = []

    def add(self, accel, gyro):
        """Add one sample: accel[3], gyro[3] in sensor axes [LSB]."""
        self.samples.append(tuple(accel) + tuple(gyro))

    def ok(self, gyro_lsb=GYRO_STILL_LSB, accel_lsb=ACCEL_STILL_LSB):
        """Return True when every axis spread is within its limit."""
        if not self.samples:
            return False
        cols = list(zip(*self.samples))
        return all(max(c) - min(c) <= (accel_lsb if k < 3 else gyro_lsb)
                   for k, c in enumerate(cols))

    def mean(self, k):
        """Return the mean of axis k (0..2 accel, 3..5 gyro) rounded half away from zero."""
        n = len(self.samples) or 1
        s = sum(x[k] for x in self.samples)
        return (s + n // 2) // n if s >= 0 else -((-s + n // 2) // n)
