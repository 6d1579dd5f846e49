"""The Python codec against the shared test vectors, and its edge cases."""
import json
from pathlib import Path

import pytest

from quad_serial_bridge import protocol as P

VECTORS = json.loads(
    (Path(P.__file__).resolve().parent / 'test_vectors.json').read_text())
BY_NAME = {f['name']: f for f in VECTORS['frames']}


def _message(vector):
    v = vector['values']
    if vector['type'] == 'telemetry':
        return P.Telemetry(v['t_us'], v['roll'], v['pitch'], v['yaw'], v['p'], v['q'], v['r'],
                           v['flags'], v['cmd_seq'], tuple(v['esc_us']))
    if vector['type'] == 'command':
        return P.Command(tuple(v['esc_us']), v['arm'], v['tel_seq'])
    if vector['type'] == 'status':
        return P.Status(**{k: tuple(x) if isinstance(x, list) else x for k, x in v.items()})
    if vector['type'] == 'request':
        return P.Request(**v)
    return P.Hello(**v)


@pytest.mark.parametrize('case', VECTORS['crc'], ids=lambda c: c['ascii'] or 'empty')
def test_crc_matches_the_catalogue(case):
    assert P.crc16(case['ascii'].encode()) == int(case['crc16'], 16)


TYPES = {'telemetry': P.TYPE_TELEMETRY, 'command': P.TYPE_COMMAND, 'hello': P.TYPE_HELLO,
         'status': P.TYPE_STATUS, 'request': P.TYPE_REQUEST, 'sim_reset': P.TYPE_SIM_RESET}


def test_every_message_type_has_a_frame_vector():
    assert set(TYPES.values()) == set(P.PAYLOAD_LEN)
    assert {TYPES[f['type']] for f in VECTORS['frames']} == set(P.PAYLOAD_LEN)


@pytest.mark.parametrize('vector', VECTORS['frames'], ids=lambda v: v['name'])
def test_encode_gives_the_vector_bytes(vector):
    if vector['type'] == 'sim_reset':
        frame = P.sim_reset_frame(vector['seq'])
    else:
        frame = P.encode(_message(vector), vector['seq'])
    assert frame.hex().upper() == vector['hex']


@pytest.mark.parametrize('vector', VECTORS['frames'], ids=lambda v: v['name'])
def test_decode_gives_the_vector_values(vector):
    frames = P.Parser().feed(bytes.fromhex(vector['hex']))
    assert len(frames) == 1 and frames[0].seq == vector['seq']
    assert frames[0].type == TYPES[vector['type']]
    assert len(frames[0].payload) == P.PAYLOAD_LEN[frames[0].type]
    if vector['type'] == 'sim_reset':     # no payload, no message class: the type is all
        assert P.decode(frames[0]) is None and vector['values'] == {}
        return
    msg = P.decode(frames[0])
    for key, want in vector['values'].items():
        got = getattr(msg, key)
        if isinstance(want, float):
            assert got == pytest.approx(want, abs=1e-9)
        else:
            assert (list(got) if isinstance(got, tuple) else got) == want


@pytest.mark.parametrize('stream', VECTORS['streams'], ids=lambda s: s['name'])
def test_parser_finds_the_stream_frames(stream):
    frames = P.Parser().feed(bytes.fromhex(stream['hex']))
    want = [bytes.fromhex(BY_NAME[n]['hex']) for n in stream['expect']]
    assert [P.encode_frame(f.type, f.seq, f.payload) for f in frames] == want


def test_frames_split_at_every_byte_are_reassembled():
    data = b''.join(bytes.fromhex(f['hex']) for f in VECTORS['frames'])
    parser = P.Parser()
    frames = [f for b in data for f in parser.feed(bytes([b]))]
    assert len(frames) == len(VECTORS['frames']) and parser.crc_errors == 0


def test_quantisation_saturates_and_maps_nan_to_zero():
    msg = P.Telemetry(0, 10.0, -10.0, float('nan'), float('inf'), -float('inf'), 0.0, 0, 0,
                      (0, 0, 0, 70000))
    got = P.decode(P.Parser().feed(P.encode(msg, 0))[0])
    assert got.roll == pytest.approx(3.2767) and got.pitch == pytest.approx(-3.2768)
    assert got.yaw == 0.0 and got.p == pytest.approx(32.767) and got.esc_us[3] == 0xFFFF


def test_wrong_length_for_its_type_decodes_to_none():
    assert P.decode(P.Frame(P.TYPE_COMMAND, 0, b'\x00' * 9)) is None
    assert P.decode(P.Frame(0x7F, 0, b'')) is None


def test_oversized_payload_is_refused_with_a_reason():
    with pytest.raises(ValueError, match='exceeds'):
        P.encode_frame(P.TYPE_COMMAND, 0, bytes(P.MAX_PAYLOAD + 1))


def test_sequence_counter_counts_wrapping_gaps():
    seq = P.SequenceCounter()
    assert [seq.update(s) for s in (254, 255, 0, 3, 4)] == [0, 0, 0, 2, 0]
    assert seq.gaps == 1 and seq.lost == 2


def test_link_budget_is_under_30_percent_at_50_hz():
    assert P.frame_len(P.TYPE_TELEMETRY) == 33 and P.frame_len(P.TYPE_COMMAND) == 17
    assert P.link_utilisation(50.0) == pytest.approx(50 * 10 * 50 / 115200)
    assert P.link_utilisation(50.0) < 0.30


def test_fast_crc_equals_the_table_reference():
    import random
    rng = random.Random(3)
    for n in range(0, 80):
        data = bytes(rng.getrandbits(8) for _ in range(n))
        assert P.crc16(data) == P.crc16_table(data)


def test_fast_encoders_equal_the_checked_payload_path():
    # encode() packs in-range values in one struct call and falls back to the saturating,
    # NaN-mapping *_payload functions otherwise; both must give the same bytes for any input.
    from hypothesis import given, settings, strategies as st
    floats = st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                       st.floats(-40.0, 40.0), st.sampled_from([3.27675, -3.27685, 32.7675]))
    widths = st.one_of(st.integers(-10, 70000), st.floats(-10.0, 70000.0),
                       st.sampled_from([1000.5, 1001.5, float('nan'), float('inf')]))
    tel = st.builds(P.Telemetry, st.integers(-5, 2**33), floats, floats, floats, floats,
                    floats, floats, st.integers(0, 300), st.integers(0, 300),
                    st.tuples(*[st.integers(-10, 70000)] * 4))
    cmd = st.builds(P.Command, st.tuples(*[widths] * 4), st.booleans(), st.integers(0, 600))

    @settings(max_examples=300, deadline=None)
    @given(tel, cmd, st.integers(0, 600))
    def check(t, c, seq):
        assert P.encode(t, seq) == P.encode_frame(P.TYPE_TELEMETRY, seq, P.telemetry_payload(t))
        assert P.encode(c, seq) == P.encode_frame(P.TYPE_COMMAND, seq, P.command_payload(c))

    check()


def test_parser_keeps_a_split_tail_and_counts_skipped_bytes():
    wire = P.encode(P.Command((1000, 1000, 1000, 1000), False), 9)
    parser = P.Parser()
    assert parser.feed(b'\x00\x01' + wire[:1]) == []          # garbage, then a lone A5
    assert parser.bytes_skipped == 2
    frames = parser.feed(bytearray(wire[1:] + wire[:10]))
    assert [f.seq for f in frames] == [9] and parser.frames_ok == 1
    assert [f.seq for f in parser.feed(memoryview(wire[10:]))] == [9]
    assert parser.bytes_skipped == 2 and parser.crc_errors == 0


def test_board_clock_unwraps_t_us_across_its_32_bit_wrap():
    clock = P.BoardClock()
    assert clock.stamp_ns(1000) == 1_000_000
    assert clock.stamp_ns(0xFFFFFF00) == 0xFFFFFF00 * 1000
    assert clock.stamp_ns(0x40) == ((1 << 32) + 0x40) * 1000      # wrapped: counted once
    assert clock.stamp_ns(0x80) == ((1 << 32) + 0x80) * 1000
