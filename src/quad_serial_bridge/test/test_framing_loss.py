"""The framing's one known loss (issue 15 item 7): shown on a stream, and its documented rate."""
import math
from pathlib import Path
import re

from quad_serial_bridge import protocol as P
from quad_serial_bridge.framing_loss import cut_frame_loss

DOC = Path(__file__).resolve().parents[3] / 'docs' / 'serial_protocol.md'


def _frame_with_crc_high(high, want):
    """Return the first telemetry frame (by t_us) whose CRC high byte is (or is not) `high`."""
    for t_us in range(10_000):
        msg = P.Telemetry(t_us, 0.1, -0.2, 0.3, 0.0, 0.0, 0.0, P.FLAG_IMU_OK, 7, (1000,) * 4)
        frame = P.encode(msg, 5)
        if (frame[-1] == high) == want:
            return frame
    raise AssertionError('no such frame')


def _whole(frame):
    (f,) = P.Parser().feed(frame)
    return f


def test_a_frame_cut_one_byte_early_with_crc_high_a5_costs_the_next_frame():
    b = P.encode(P.Telemetry(1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2, 8, (1000,) * 4), 6)
    c = P.encode(P.Telemetry(2, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2, 9, (1000,) * 4), 7)
    unlucky = _frame_with_crc_high(0xA5, True)
    got = P.Parser().feed(unlucky[:-1] + b + c)
    # The cut frame is completed by b's sync byte and accepted as itself; b is lost.
    assert got == [_whole(unlucky), _whole(c)]
    usual = _frame_with_crc_high(0xA5, False)
    parser = P.Parser()
    assert parser.feed(usual[:-1] + b + c) == [_whole(b), _whole(c)]
    assert parser.crc_errors == 1


def _documented():
    text = DOC.read_text()
    m = re.search(r'\*\*([\d ]+) of ([\d ]+)\*\* frames cut one byte early', text)
    assert m, f'{DOC.name} does not state the measured rate of the cut-frame loss'
    return int(m.group(1).replace(' ', '')), int(m.group(2).replace(' ', ''))


def test_the_documented_rate_is_what_the_codec_does():
    lost_doc, n_doc = _documented()
    rate = lost_doc / n_doc
    assert abs(rate - 1 / 256) < 5 * math.sqrt(1 / 256 / n_doc)     # one CRC byte: 1/256
    n = 20_000
    lost, wrong = cut_frame_loss(n, cut=1, seed=1)
    assert wrong == 0
    assert abs(lost - n * rate) <= 5 * math.sqrt(n * rate), (lost, n * rate)
