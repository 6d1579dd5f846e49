"""
The framing's one known loss, measured: a frame cut short followed by a whole frame (pure).

A telemetry frame whose last byte (the CRC's high byte) never arrived is completed by the next
frame's first sync byte 0xA5. When its CRC high byte happens to be 0xA5 the CRC matches: the
cut frame is accepted (with its own, correct content) and the next frame, its sync consumed, is
lost. `cut_frame_loss` counts how often that happens over telemetry frames with random payloads
(a cut of `cut` bytes; from 2 bytes on, the next frame's bytes must match the whole 16-bit CRC).
docs/serial_protocol.md quotes the figure; benchmarks/bench_serial.py measures it.
"""
import random

from . import protocol as P

PAYLOAD = P.PAYLOAD_LEN[P.TYPE_TELEMETRY]   # random payload bytes: the parser reads no field


def cut_frame_loss(n, cut=1, seed=0):
    """
    Return (frames lost, wrong frames accepted) over `n` trials of a frame cut `cut` bytes early.

    Each trial feeds a fresh parser the cut frame and then two whole frames; a frame is lost
    when one of the two whole frames does not come out, wrong when a frame that comes out is
    none of the three frames as sent.
    """
    rng = random.Random(seed)
    lost = wrong = 0
    for _ in range(n):
        seq = rng.getrandbits(8)
        sent = [P.encode_frame(P.TYPE_TELEMETRY, seq + k, rng.randbytes(PAYLOAD))
                for k in range(3)]
        whole = [P.Parser().feed(f)[0] for f in sent]
        got = P.Parser().feed(sent[0][:-cut] + sent[1] + sent[2])
        lost += (whole[1] not in got) + (whole[2] not in got)
        wrong += sum(1 for f in got if f not in whole)
    return lost, wrong
