"""Serial link figures: codec time per 50 Hz cycle and the fraction of 115200 baud used.

serial_codec_us: median time [us] to encode + decode one telemetry and one command frame
(Python codec, quad_serial_bridge.protocol), over `--repeats` blocks of 1000 cycles.
serial_link_utilisation: telemetry + command frame bytes at 50 Hz, 10 bits a byte (8N1), as a
fraction of one direction's 115200 baud (both directions summed: the conservative figure).
"""
import argparse
import json
import statistics
import time

from quad_serial_bridge import protocol as P


def codec_cycle_us(repeats=31, block=1000):
    """Return the per-cycle times [us] of `repeats` blocks of encode + decode."""
    tel = P.Telemetry(123456, 0.26, -0.12, 3.1, 1.5, -0.25, 0.01, 3, 7, (1350, 1420, 1380, 1401))
    cmd = P.Command((1234.0, 1500.0, 1777.0, 2000.0), True)
    parser = P.Parser()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for i in range(block):
            for frame in parser.feed(P.encode(tel, i) + P.encode(cmd, i)):
                P.decode(frame)
        times.append((time.perf_counter() - t0) / block * 1e6)
    return times


def main():
    """Measure, print and write the figures."""
    ap = argparse.ArgumentParser(description=__doc__.split('\n')[0])
    ap.add_argument('--out', help='JSON output path')
    ap.add_argument('--repeats', type=int, default=31)
    args = ap.parse_args()
    times = codec_cycle_us(args.repeats)
    figures = {
        'serial_codec_us': {'value': statistics.median(times), 'unit': 'us',
                            'target': '<= 20', 'runs': len(times)},
        'serial_link_utilisation': {'value': P.link_utilisation(50.0), 'unit': 'fraction',
                                    'target': '< 0.30', 'runs': 1},
    }
    for name, f in figures.items():
        print(f"{name:28s} {f['value']:10.4f} {f['unit']:9s} target {f['target']}")
    if args.out:
        with open(args.out, 'w') as fh:
            json.dump(figures, fh, indent=1)


if __name__ == '__main__':
    main()
