"""Serial link figures: codec time per 50 Hz cycle and the fraction of 115200 baud used.

serial_codec_us: median time [us] to encode + decode one telemetry and one command frame
(Python codec, quad_serial_bridge.protocol: encode both, feed the bytes to a Parser, decode
both frames), over `--repeats` blocks of 1000 cycles.
serial_codec_vs_reference: the same median divided by the median of a fixed pure-Python
reference workload timed in interleaved blocks of the same run, so a loaded (shared) machine
can be compared across runs: the ratio moves much less than the absolute time.
serial_link_utilisation: telemetry + command frame bytes at 50 Hz, 10 bits a byte (8N1), as a
fraction of one direction's 115200 baud (both directions summed: the conservative figure).
"""
import argparse
import json
import os
import statistics
import time

from quad_serial_bridge import protocol as P


def _reference(n=200):
    """Fixed interpreter workload (~ the same mix as the codec: calls, tuples, int ops)."""
    acc = 0
    for i in range(n):
        t = (i, i + 1, i ^ 0x5A)
        acc = (acc + t[2] * 3) & 0xFFFF
    return acc


def codec_cycle_us(repeats=31, block=1000):
    """Return (codec per-cycle times [us], reference per-call times [us]), interleaved blocks."""
    tel = P.Telemetry(123456, 0.26, -0.12, 3.1, 1.5, -0.25, 0.01, 3, 7, (1350, 1420, 1380, 1401))
    cmd = P.Command((1234.0, 1500.0, 1777.0, 2000.0), True)
    parser = P.Parser()
    encode, decode, feed = P.encode, P.decode, parser.feed
    times, ref = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i in range(block):
            for frame in feed(encode(tel, i) + encode(cmd, i)):
                decode(frame)
        times.append((time.perf_counter() - t0) / block * 1e6)
        t0 = time.perf_counter()
        for _ in range(block):
            _reference()
        ref.append((time.perf_counter() - t0) / block * 1e6)
    if parser.frames_ok != 2 * repeats * block or parser.crc_errors:
        raise RuntimeError('the codec benchmark lost frames: the parser is broken.')
    return times, ref


def main():
    """Measure, print and write the figures."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--out', help='JSON output path')
    ap.add_argument('--repeats', type=int, default=31)
    ap.add_argument('--quick', action='store_true', help='11 blocks instead of --repeats')
    args = ap.parse_args()
    times, ref = codec_cycle_us(11 if args.quick else args.repeats)
    codec = statistics.median(times)
    figures = {
        'serial_codec_us': {'value': codec, 'unit': 'us', 'target': '<= 20',
                            'runs': len(times)},
        'serial_codec_vs_reference': {'value': codec / statistics.median(ref), 'unit': 'ratio',
                                      'target': 'informative', 'runs': len(times)},
        'serial_link_utilisation': {'value': P.link_utilisation(50.0), 'unit': 'fraction',
                                    'target': '< 0.30', 'runs': 1},
    }
    for name, f in figures.items():
        print(f"{name:28s} {f['value']:10.4f} {f['unit']:9s} target {f['target']}")
    print(f'(codec blocks min {min(times):.2f} / max {max(times):.2f} us; reference median '
          f'{statistics.median(ref):.2f} us; load average {os.getloadavg()[0]:.2f})')
    if args.out:
        with open(args.out, 'w') as fh:
            json.dump(figures, fh, indent=1)


if __name__ == '__main__':
    main()
