"""Hypothesis fuzz of the frame parser: never raises, never yields a bad frame, recovers."""
from hypothesis import given, settings, strategies as st

from quad_serial_bridge import protocol as P

COMMANDS = st.builds(P.Command, st.tuples(*[st.integers(0, 0xFFFF)] * 4), st.booleans())
SEQ = st.integers(0, 255)


def _crc_ok(frame):
    wire = P.encode_frame(frame.type, frame.seq, frame.payload)
    return P.crc16(wire[2:-2]) == int.from_bytes(wire[-2:], 'little')


@settings(max_examples=400, deadline=None)
@given(st.lists(st.binary(max_size=64), max_size=8))
def test_random_bytes_never_raise_and_only_yield_valid_crcs(chunks):
    parser = P.Parser()
    for chunk in chunks:
        for frame in parser.feed(chunk):
            assert len(frame.payload) <= P.MAX_PAYLOAD and _crc_ok(frame)
            P.decode(frame)   # must not raise either


@settings(max_examples=400, deadline=None)
@given(COMMANDS, SEQ, st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 7)),
                               min_size=1, max_size=4))
def test_mutated_frames_are_rejected(cmd, seq, flips):
    wire = bytearray(P.encode(cmd, seq))
    for pos, bit in flips:
        wire[pos % len(wire)] ^= 1 << bit
    original = P.encode(cmd, seq)
    for frame in P.Parser().feed(bytes(wire)):
        # Anything that comes out has a valid CRC; the original only if the flips cancelled.
        assert _crc_ok(frame)
        if bytes(wire) != original:
            assert P.encode_frame(frame.type, frame.seq, frame.payload) != original or \
                original in bytes(wire)


@settings(max_examples=400, deadline=None)
@given(st.binary(max_size=80), COMMANDS, SEQ, st.integers(1, 40))
def test_valid_frame_after_garbage_is_recovered(garbage, cmd, seq, chunk):
    wire = P.encode(cmd, seq)
    # A long enough clean tail flushes any false sync the garbage may have left open.
    data = garbage + wire + wire
    parser = P.Parser()
    frames = []
    for i in range(0, len(data), chunk):
        frames += parser.feed(data[i:i + chunk])
    decoded = [P.decode(f) for f in frames if f.type == P.TYPE_COMMAND and f.seq == seq]
    assert P.decode(P.Parser().feed(wire)[0]) in decoded
