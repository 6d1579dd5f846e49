"""The IMU calibration record, orientation and stillness: Python mirror == firmware C code."""
from pathlib import Path
import random
import shutil
import subprocess

import pytest

from quad_serial_bridge import calibration as C

HERE = Path(__file__).resolve().parent
FIRMWARE = HERE.parent / 'firmware' / 'quad_stand'


@pytest.fixture(scope='module')
def qcal(tmp_path_factory):
    """Compile qcal.c + qproto.c with the host gcc; return a function running harness lines."""
    gcc = shutil.which('gcc')
    assert gcc, 'gcc is missing: install build-essential (scripts/apt-packages.txt).'
    exe = tmp_path_factory.mktemp('cc') / 'qcal_harness'
    subprocess.run([gcc, '-std=c99', '-Wall', '-Wextra', '-Werror', '-O2', '-I', str(FIRMWARE),
                    str(HERE / 'qcal_harness.c'), str(FIRMWARE / 'qcal.c'),
                    str(FIRMWARE / 'qproto.c'), '-o', str(exe)], check=True)

    def run(lines):
        out = subprocess.run([str(exe)], input='\n'.join(lines) + '\n', capture_output=True,
                             text=True, timeout=30, check=True).stdout
        return out.splitlines()
    return run


def test_record_bytes_agree_and_round_trip(qcal):
    rng = random.Random(5)
    cases = [(0, 0, (0, 0, 0), (0, 0)), (7, 3, (-32768, 32767, -1), (1000, -500))]
    cases += [(rng.randrange(8), rng.randrange(4), tuple(rng.randint(-32768, 32767)
                                                         for _ in range(3)),
               (rng.randint(-32768, 32767), rng.randint(-32768, 32767))) for _ in range(50)]
    lines = [f'P {o} {v} {b[0]} {b[1]} {b[2]} {t[0]} {t[1]}' for o, v, b, t in cases]
    for (o, v, b, t), got in zip(cases, qcal(lines)):
        data = C.pack(o, v, b, t)
        assert got == data.hex().upper() and len(data) == C.RECORD_LEN
        assert C.unpack(data) == (C.OK, {'orientation': o, 'valid': v, 'gyro_bias': b,
                                         'trim': t})


def test_unpack_rejects_erased_corrupt_and_unknown_versions_like_the_firmware(qcal):
    good = bytearray(C.pack(2, 3, (30, -20, 12), (1000, -500)))
    flipped = bytearray(good)
    flipped[6] ^= 0x10
    v2 = bytearray(good)
    v2[1] = 2
    import struct
    v2[14:16] = struct.pack('<H', C.P.crc16(bytes(v2[:14])))
    cases = {'good': (good, C.OK), 'erased': (b'\xff' * 16, C.EMPTY),
             'flipped': (flipped, C.BAD_CRC), 'zeros': (bytes(16), C.BAD_CRC),
             'version 2': (v2, C.BAD_VERSION)}
    out = qcal([f'U {bytes(d).hex()}' for d, _ in cases.values()])
    for (name, (data, want)), line in zip(cases.items(), out):
        assert C.unpack(bytes(data))[0] == want == int(line.split()[0]), name


def test_orientation_agrees_and_turns_gravity_as_documented(qcal):
    vectors = [(100, 20, 8000), (-32768, 32767, -5), (0, -8192, 0)]
    lines = [f'O {o} {x} {y} {z}' for o in range(8) for x, y, z in vectors]
    got = [tuple(int(v) for v in line.split()) for line in qcal(lines)]
    assert got == [C.orient(o, v) for o in range(8) for v in vectors]
    # Sensor X pointing left (1): the sensor's -Y axis is the body's +X.
    assert C.orient(1, (0, -100, 0)) == (100, 0, 0)
    assert C.orient(4, (0, 0, 8192)) == (0, 0, -8192)     # upside down: gravity reversed


def test_stillness_and_means_agree(qcal):
    rng = random.Random(9)
    windows = []
    for spread in (0, 50, 199, 200, 201, 400, 1000):
        windows.append([tuple(rng.randint(-spread // 2, spread // 2) + base for base in
                              (0, 0, 8192, 30, -20, 12)) for _ in range(60)])
    lines = [f'S 200 400 {len(w)} ' + ' '.join(' '.join(str(v) for v in s) for s in w)
             for w in windows]
    for w, line in zip(windows, qcal(lines)):
        s = C.Stillness()
        for sample in w:
            s.add(sample[:3], sample[3:])
        got = [int(v) for v in line.split()]
        assert got == [int(s.ok()), *(s.mean(k) for k in range(6))]
    assert [int(x.split()[0]) for x in qcal(lines)][:3] == [1, 1, 1]
    assert int(qcal(lines)[-1].split()[0]) == 0
