"""
`python -m quad_identification BAG --out config/plant_sim.<name>.yaml`: identify a stand.

Reads one recorded identification flight (any rosbag2 with /attitude, /esc_command and
/attitude_setpoint), fits the stand model to it and writes a plant_sim parameter file that
plant_sim (--params-file), the batch evaluator and `quad_tuning.tune --plant-params` load as
they are, plus a fit report beside it (.report.md, .report.json, .fit.png).
"""
import argparse
import shlex
import sys
import time
from pathlib import Path

from quad_plant_sim import inputs

from . import fit
from .params_file import base_plant_file, load_plant_params, write_plant_file
from .pipeline import IdentifyError, identify
from .recording import LINKS, RecordingError, read_recording


def build_parser():
    """Return the command-line parser."""
    p = argparse.ArgumentParser(prog='python -m quad_identification',
                                description=__doc__.split('\n\n')[0].split(': ', 1)[1])
    p.add_argument('bag', help='rosbag2 folder of the identification flight')
    p.add_argument('--out', required=True, help='plant parameter file to write')
    p.add_argument('--base', default=None,
                   help='plant file whose other values are kept (default config/plant_sim.yaml)')
    p.add_argument('--fix', default='',
                   help='comma-separated parameters to keep at the base value')
    p.add_argument('--window-s', type=float, default=4.0,
                   help='longest shooting window [s] (the fit starts at 1 s and doubles)')
    p.add_argument('--delay', choices=('auto', '0', '1'), default='auto',
                   help='sensor delay in samples (auto: the one that fits better)')
    p.add_argument('--command-lag-ms', default='0',
                   help='how long after its sample a command reaches the motors [ms], within '
                        'one sample period, or auto (the one that fits best, in steps of '
                        'integration.substep_s); default 0: the lockstep graph. A stand flown in '
                        'real time: auto (docs/your_stand.md)')
    p.add_argument('--link', choices=LINKS, default='auto',
                   help='how the commands reached the stand: serial (serial_bridge: whole '
                        'microseconds), graph (plant_sim: as published); auto: serial when '
                        'the bag holds /esc_applied (default)')
    p.add_argument('--quiet', action='store_true', help='no progress lines')
    return p


def _free(fix):
    names = [n.strip() for n in fix.split(',') if n.strip()]
    unknown = [n for n in names if n not in fit.FREE]
    if unknown:
        raise ValueError(f'--fix: {", ".join(unknown)} not fitted; fitted are '
                         f'{", ".join(fit.FREE)}.')
    free = [n for n in fit.FREE if n not in names]
    if not free:
        raise ValueError('--fix leaves nothing to fit.')
    return free


def run(args, command):
    """Identify and write the outputs; return the report dict."""
    from quad_plant_sim.params import resolve
    from . import report
    start = time.monotonic()
    base_path = base_plant_file(args.base)
    base = resolve(load_plant_params(base_path))
    free = _free(args.fix)
    if not 0.2 <= args.window_s <= 5.0:
        raise ValueError('--window-s must be within [0.2, 5] s.')
    say = None if args.quiet else (lambda text: print(text, file=sys.stderr, flush=True))
    rec = read_recording(args.bag, link=args.link)
    if say:
        say(f'{rec.source}: {rec.n} samples at {rec.rate_hz:.1f} Hz ({rec.n / rec.rate_hz:.1f} '
            f's), {len(rec.segments) - 1} gap(s), {rec.filled_esc} command(s) filled, '
            f'commands as the {rec.link} link carried them'
            + (f', {rec.from_board} taken from the board\'s pulses (/esc_applied)'
               if rec.from_board else '')
            + (f'; left out: {rec.disarmed_cut[0]} sample(s) before the board armed, '
               f'{rec.disarmed_cut[1]} after it disarmed' if any(rec.disarmed_cut) else '')
            + (' (no /esc_applied in the bag: give --link serial for a flight through '
               'serial_bridge)' if args.link == 'auto' and rec.link == 'graph' else ''))
    delays = (0, 1) if args.delay == 'auto' else (int(args.delay),)
    lags = command_lags(args.command_lag_ms, base, rec.rate_hz)
    ident = identify(rec, base, free, args.window_s, delays, progress=say, lags=lags)
    lag = int(ident.lag)
    check_explained(rec, ident, refuse=free == list(fit.FREE))
    values = dict(ident.values, **ident.noise_params)
    values['sensor.delay_samples'] = ident.delay
    if abs(rec.rate_hz - base['rate_hz']) > 1e-6 * rec.rate_hz:
        values['rate_hz'] = round(rec.rate_hz, 6)
    seconds = time.monotonic() - start
    lines = [f'Identified from {rec.source} ({rec.n} samples) by:', f'  {command}',
             'Fitted (value +- 95 % CI); everything else is from ' + str(base_path) + ':']
    lines += [f'  {n} = {ident.values[n]:.6g} +- {ident.ci95[n]:.2g}' for n in ident.values]
    lines += [f'  sensor.delay_samples = {ident.delay}; noise from the hold: attitude '
              f'{ident.sigma[0]:.3g} rad, rate {ident.sigma[1]:.3g} rad/s']
    lag_ms = lag * base['integration.substep_s'] * 1e3
    if lag:
        lines += [f'  (fitted with the commands reaching the motors {lag_ms:g} ms after their '
                  'sample; plant_sim and the batch evaluator apply them at the sample)']
    write_plant_file(args.out, base_path, values, '\n'.join(lines))
    rep = report.write(args.out, rec, ident, command, seconds, lag_ms)
    return rep


def command_lags(text, base, rate_hz):
    """Return the candidate command lags [sub-steps] of --command-lag-ms (ValueError if bad)."""
    h = base['integration.substep_s']
    n_sub = fit.substeps_per_sample(rate_hz, base)
    if text == 'auto':
        return 'auto'          # identify's coarse-to-fine search over [0, n_sub)
    period_ms = 1e3 / rate_hz
    lag = int(round(parse_lag_ms(text) * 1e-3 / h))
    if lag >= n_sub:
        raise ValueError(f'--command-lag-ms must be below {period_ms:g} ms (one sample period '
                         f'at {rate_hz:g} Hz), got {text}.')
    return (lag,)


def parse_lag_ms(text):
    """Return --command-lag-ms as a float >= 0 (ValueError with the option's name)."""
    try:
        value = float(text)
    except ValueError:
        value = float('nan')
    if not value >= 0.0:      # NaN too
        raise ValueError(f'--command-lag-ms takes a number of ms >= 0 or auto, got {text!r}.')
    return value


MAX_NOISE_RATIO = 2.0
"""A twin whose worst angle residual exceeds this many times the hold's noise is refused."""


def check_explained(rec, ident, refuse=True):
    """
    Refuse a fit that does not explain the flight down to the sensor noise (IdentifyError).

    The CIs assume residuals at the noise measured on the hold: a fit of a lockstep rehearsal
    has 0.97x; issue 26's realtime flight through serial_bridge had 6.9x and later 16.6x, with
    the truth outside nearly every CI, and was written with exit 0. With --fix the user holds
    some values at the base file's (which may not be the stand's): then only a warning.
    The cause on that path: each command reaches the motors at its own time in the period (2-9
    ms after its sample), the fit holds it a fixed --command-lag-ms; the pivot's stick-slip
    turns a millisecond of difference into degrees (docs/your_stand.md).
    """
    from . import report
    if not ident.hold:
        return
    ratio = report.noise_ratio(report.residual_rms(ident.fit), ident.sigma[0])
    if ratio > MAX_NOISE_RATIO and not refuse:
        print(f'warning: the worst angle residual is {ratio:.1f}x the sensor noise on the hold '
              '(--fix holds values the stand may not have); the CIs assume about 1x.',
              file=sys.stderr)
    elif ratio > MAX_NOISE_RATIO:
        raise IdentifyError(
            f'the fitted twin does not explain {rec.source}: its worst angle residual is '
            f'{ratio:.1f}x the sensor noise on the hold (a fit that explains a flight is about '
            f'1x; the limit is {MAX_NOISE_RATIO:g}x), so its values and CIs cannot be trusted. '
            'The stand or the recording does something the model lacks: on a stand flown in '
            'real time, commands that reach the motors at varying times after the sample '
            'they answer (the fit holds each one --command-lag-ms after it; the pivot '
            'friction makes a millisecond matter); fly again, or check the recording.')


def check_inputs(args):
    """Check --base, --out and --fix before anything is read (the bag: read_recording)."""
    if args.base is not None:
        inputs.plant_file(args.base, '--base')
    if args.command_lag_ms != 'auto':       # the period is checked with the bag
        parse_lag_ms(args.command_lag_ms)
    if Path(args.out).is_dir():
        raise inputs.InputError(f'--out: {args.out} is a folder; pass the plant file to write '
                                '(e.g. config/plant_sim.mystand.yaml).')
    _free(args.fix)


def main(argv=None):
    """Parse, identify, print the parameters; 0 on success, 2 with one sentence on error."""
    argv = sys.argv[1:] if argv is None else argv
    args = build_parser().parse_args(argv)
    command = 'python -m quad_identification ' + ' '.join(shlex.quote(a) for a in argv)
    try:
        check_inputs(args)
        rep = run(args, command)
    except (RecordingError, IdentifyError, ValueError) as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    for name, p in rep['parameters'].items():
        print(f"{name:<32} {p['value']:>12.5g} +- {p['ci95']:<9.2g} {p['unit']}")
    print(f"sensor.delay_samples {rep['sensor.delay_samples']}; residual RMS "
          + ', '.join(f"{a} {r['angle_deg']:.3f} deg" for a, r in rep['residual_rms'].items())
          + f"; {rep['identify_seconds']:.1f} s")
    print(f'wrote {args.out} and its report')
    return 0
