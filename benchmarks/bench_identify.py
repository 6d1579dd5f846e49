"""
Identification where the truth is known (issue 18 §3): time of one 60 s flight, parameter errors.

`python benchmarks/bench_identify.py --out F.json [--quick]` draws stands from seeds 21..30
(held out: the method was developed on seeds 1-10, the tests use 2 and 3; --quick: 21..23)
(quad_identification.flight.random_stand: inertia +-30 %, motor constant +-20 %, friction
x0.5-2, CG 0-1 cm, noise x0.3-3), flies config/scenarios/identify.yaml on each with the PID
preset, records the bag, identifies it (the command-line path) and compares with the truth.
Errors are the worst over the seeds; replay = the twin and the true stand flown closed loop on
the pulse and identify scenarios with the noise off, RMS of the attitude difference.
"""
import statistics
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import benchlib  # noqa: E402


def main():
    """Run the seeds, print and save the figures."""
    args = benchlib.parse_args(__doc__.splitlines()[1])
    from quad_identification import fit
    from quad_identification.validation import validate
    seeds = range(21, 24 if args.quick else 31)
    rows = []
    with tempfile.TemporaryDirectory() as tmp, benchlib.StealMeter() as steal:
        validate(0, tmp)                                     # compile and warm the caches
        for seed in seeds:
            r = validate(seed, tmp)
            rows.append(r)
            e = r['errors']
            print(f"seed {seed}: {r['identify_seconds']:.1f} s, inertia "
                  + ' '.join(f'{100 * e[n]:+.2f}' for n in fit.INERTIAS)
                  + f" %, motor {100 * e['model.motor_torque_constant']:+.2f} %, friction "
                  + ' '.join(f'{100 * e[n]:+.0f}' for n in fit.VISCOUS + fit.COULOMB)
                  + f" %, replay {r['replay_pulse_rms_deg']:.3f} deg", file=sys.stderr)
    n = len(rows)

    def worst(names):
        return 100 * max(abs(r['errors'][k]) for r in rows for k in names)

    covered = sum(abs(r['twin'][k] - r['truth'][k]) <= r['report']['parameters'][k]['ci95']
                  for r in rows for k in fit.FREE)
    within = sum(abs(r['errors'][k]) <= 0.25 for r in rows for k in fit.VISCOUS + fit.COULOMB)
    figures = {
        'identify_seconds': benchlib.figure(
            statistics.median(r['identify_seconds'] for r in rows), 's', '<= 60', n),
        'identify_inertia_error_max_pct': benchlib.figure(worst(fit.INERTIAS), '%', '<= 5', n),
        'identify_motor_constant_error_max_pct': benchlib.figure(
            worst(('model.motor_torque_constant',)), '%', '<= 5', n),
        'identify_viscous_friction_error_max_pct': benchlib.figure(worst(fit.VISCOUS), '%',
                                                                   '<= 25', n),
        'identify_coulomb_friction_error_max_pct': benchlib.figure(worst(fit.COULOMB), '%',
                                                                   '<= 25', n),
        'identify_friction_within_25pct_share': benchlib.figure(
            100.0 * within / (6 * n), '%', '100', n),
        'identify_ci95_coverage_pct': benchlib.figure(
            100.0 * covered / (len(fit.FREE) * n), '%', '~95', n),
        'identify_cg_height_error_max_mm': benchlib.figure(
            1000 * max(abs(r['errors']['stand.cg_height']) for r in rows), 'mm', '', n),
        'identify_noise_error_max_pct': benchlib.figure(
            worst(('sensor.attitude_noise_std', 'sensor.rate_noise_std')), '%', '', n),
        'identify_delay_wrong_count': benchlib.figure(
            sum(r['errors']['sensor.delay_samples'] != 0 for r in rows), 'stands', '0', n),
        'identify_replay_pulse_rms_max_deg': benchlib.figure(
            max(r['replay_pulse_rms_deg'] for r in rows), 'deg', '<= 0.5', n),
        'identify_replay_identify_rms_max_deg': benchlib.figure(
            max(r['replay_rms_deg'] for r in rows), 'deg', '<= 0.5', n),
        'identify_steal_pct': benchlib.figure(steal.rounded(), '%', '', 1),
    }
    benchlib.emit(figures, args.out)


if __name__ == '__main__':
    main()
