"""The firmware's C codec, compiled for the host with gcc, against the shared test vectors."""
import json
from pathlib import Path
import shutil
import subprocess

import pytest

from quad_serial_bridge import protocol as P

HERE = Path(__file__).resolve().parent
PKG = HERE.parent
FIRMWARE = PKG / 'firmware' / 'quad_stand'
VECTORS = PKG / 'quad_serial_bridge' / 'test_vectors.json'
TYPES = {'telemetry': P.TYPE_TELEMETRY, 'command': P.TYPE_COMMAND, 'hello': P.TYPE_HELLO,
         'status': P.TYPE_STATUS, 'request': P.TYPE_REQUEST, 'sim_reset': P.TYPE_SIM_RESET}
RAW_ORDER = {
    'sim_reset': [],
    'telemetry': ['t_us', 'roll', 'pitch', 'yaw', 'p', 'q', 'r', 'flags', 'cmd_seq', 'esc_us'],
    'command': ['esc_us', 'arm', 'tel_seq'],
    'hello': ['protocol', 'fw_major', 'fw_minor', 'reset_flags', 'telemetry_hz'],
    'status': ['mode', 'status', 'req_id', 'req_code', 'req_result', 'orientation', 'ramp_ms',
               'vbat_mv', 'vbat_min_mv', 'gyro_bias', 'trim'],
    'request': ['code', 'arg', 'value', 'req_id'],
}


def _raw_fields(kind, raw):
    out = []
    for key in RAW_ORDER[kind]:
        value = raw[key]
        out.extend(value if isinstance(value, list) else [int(value)])
    return out


def _harness_input():
    vectors = json.loads(VECTORS.read_text())
    lines = [f"C {c['ascii'].encode().hex() or '-'} {c['crc16']}" for c in vectors['crc']]
    by_name = {}
    for f in vectors['frames']:
        by_name[f['name']] = f
        fields = ' '.join(str(v) for v in _raw_fields(f['type'], f['raw']))
        lines.append(f"F {TYPES[f['type']]} {f['seq']} {f['hex']} {fields}")
    for s in vectors['streams']:
        expect = ' '.join(f"{TYPES[by_name[n]['type']]} {by_name[n]['seq']}" for n in s['expect'])
        lines.append(f"S {s['hex']} {len(s['expect'])} {expect}")
    return lines


@pytest.fixture(scope='module')
def harness(tmp_path_factory):
    """Compile the harness and the firmware codec with the host gcc (-Wall -Werror)."""
    gcc = shutil.which('gcc')
    assert gcc, 'gcc is missing: install build-essential (scripts/apt-packages.txt).'
    exe = tmp_path_factory.mktemp('cc') / 'vectors_harness'
    subprocess.run([gcc, '-std=c99', '-Wall', '-Wextra', '-Werror', '-O2', '-I', str(FIRMWARE),
                    str(HERE / 'vectors_harness.c'), str(FIRMWARE / 'qproto.c'), '-o', str(exe)],
                   check=True)
    return exe


def test_c_codec_passes_every_vector(harness):
    lines = _harness_input()
    # Every message type the Python codec knows is exercised here too.
    assert {int(x.split()[1]) for x in lines if x.startswith('F ')} == set(P.PAYLOAD_LEN)
    run = subprocess.run([str(harness)], input='\n'.join(lines) + '\n', capture_output=True,
                         text=True, timeout=30)
    assert run.returncode == 0, run.stdout + run.stderr
    assert run.stdout.count('ok') == len(lines)


def test_c_harness_detects_a_wrong_vector(harness):
    # GIVEN a vector with one byte of the payload changed, WHEN checked, THEN the harness fails.
    line = next(x for x in _harness_input() if x.startswith('F 2 '))
    parts = line.split(' ')
    parts[3] = parts[3][:12] + ('0' if parts[3][12] != '0' else '1') + parts[3][13:]
    run = subprocess.run([str(harness)], input=' '.join(parts) + '\n', capture_output=True,
                         text=True, timeout=30)
    assert run.returncode != 0 and 'FAIL' in run.stdout


def test_c_and_python_parsers_agree_on_random_streams(harness):
    # Random streams of valid frames, garbage and bit flips: both find the same frames.
    import random
    rng = random.Random(7)
    lines = []
    for _ in range(200):
        data = bytearray()
        for _ in range(rng.randint(1, 4)):
            kind = rng.random()
            if kind < 0.4:
                data += P.encode(P.Command((rng.randint(900, 2100),) * 4, rng.random() < .5),
                                 rng.randint(0, 255))
            elif kind < 0.7:
                data += bytes(rng.randint(0, 255) for _ in range(rng.randint(0, 20)))
            else:
                frame = bytearray(P.encode(P.Hello(1, 1, 0, 1, 50), rng.randint(0, 255)))
                frame[rng.randrange(len(frame))] ^= 1 << rng.randrange(8)
                data += frame
        frames = P.Parser().feed(bytes(data))
        expect = ' '.join(f'{f.type} {f.seq}' for f in frames)
        lines.append(f'S {data.hex() or "-"} {len(frames)} {expect}'.rstrip())
    run = subprocess.run([str(harness)], input='\n'.join(lines) + '\n', capture_output=True,
                         text=True, timeout=30)
    assert run.returncode == 0, run.stdout
