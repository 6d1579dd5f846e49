"""
`python -m quad_experiments.fil_causes`: which difference of the FIL path costs what, one by one.

FIL (docs/hil.md) differs from the simulation in several ways at once. This flies the batch
simulation's loop (AttitudeLaw + the stand model, one sample at a time in the lockstep order:
measure -> law -> 20 sub-steps of 1 ms) with each difference switched on alone, then all of
them, so a cost change can be put on its cause:

  body_rates   the controller gets the gyro's body rates (p, q, r) as e-dot's rates, not the
               Euler rates (what serial_bridge published before issue 24's fix);
  link_delay   the command acts FIL_LINK_DELAY_S (11 ms) after its sample, as in FIL: the
               telemetry frame on the wire (2.9 ms), fil_board's --link-delay (4 ms, counted
               from the frame's end), the command on the wire (1.5 ms), the next 400 Hz ESC
               period (1.25 ms on average) and its pulse (fil_board takes a width when the
               pulse ends, ~1.5 ms);
  esc_us       pulse widths in whole us (the COMMAND frame), then Timer1's 0.5 us ticks;
  telemetry    the frame's resolution: angles in 1e-4 rad, rates in 1e-3 rad/s;
  sensor_200hz the sensor model sampled every 5 ms (fil_board's MPU6050 period) and its latest
               sample sent: its one-sample delay is then 5 ms, not the simulation's 20 ms (the
               delay line counts samples), about the MPU6050's own low-pass delay at the
               firmware's DLPF_CFG 3 (4.8 ms gyro, 4.9 ms accelerometer);
  firmware     the firmware's estimate instead of the sensor model's 50 Hz sample: the stand
               measured at 200 Hz (as sensor_200hz) into int16 registers
               (8192 LSB/g, 65.5 LSB per deg/s), the complementary filter (tau 0.5 s) and the
               integrated yaw of quad_stand.ino's imu_update, telemetry every 4th IMU period
               with the filter's state and the last gyro rates; the registers read 2.5 ms
               after they were set (the mean of the phase between the firmware's 5 ms
               schedule and fil_board's, fixed at boot). A model of the firmware's
               arithmetic in float64 (the ATmega's float32, its gyro bias residue, its loop's
               exact phase and the frames' jitter are not in it): the FIL runs themselves say
               what the compiled code does.

`none` must give the batch simulation's cost (seed_study.SeedStudy, the same seeds): the
check that this loop is the simulation's. Writes a JSON file and prints the table:

    python -m quad_experiments.fil_causes --seeds 3 --out results/fil/causes.json
"""
import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

from quad_attitude_control import interface as itf
from quad_attitude_control.law import AttitudeLaw
from quad_experiments import report
from quad_experiments.demo_run import DEMO_SEED
from quad_plant_sim.stand import Stand
from quad_serial_bridge import protocol
from quad_serial_bridge.fil_board import GYRO_LSB_PER_DEG_S, mpu_registers, MPU_PERIOD_S
from quad_scenarios.metrics import axis_metrics
from quad_scenarios.scenario import load_scenario

EFFECTS = ('body_rates', 'link_delay', 'esc_us', 'telemetry', 'sensor_200hz', 'firmware')
TAU_S = 0.5                         # quad_stand.ino COMPLEMENTARY_TAU_S
BYTE_S = 10.0 / 115200.0            # one byte on the wire, 8N1
ESC_PERIOD_S = 0.0025               # quad_stand.ino ESC_PERIOD_US (400 Hz)
PULSE_S = 0.0015                    # a pulse acts on the stand when it ends (fil_board)
# From the firmware's telemetry frame to its answer acting on the stand in FIL: the frame on
# the wire, fil_board's --link-delay (4 ms, counted from the frame's last byte), the command on
# the wire, half an ESC period on average before the next pulse starts, and that pulse.
FIL_LINK_DELAY_S = (protocol.frame_len(protocol.TYPE_TELEMETRY) * BYTE_S + 0.004
                    + protocol.frame_len(protocol.TYPE_COMMAND) * BYTE_S + ESC_PERIOD_S / 2.0
                    + PULSE_S)
LINK_DELAY_S = FIL_LINK_DELAY_S
IMU_AGE_S = 0.0025                  # the MPU registers' mean age at the firmware's read
GYRO_RAD_S_PER_LSB = math.pi / 180.0 / GYRO_LSB_PER_DEG_S


class LatestSample:
    """The sensor model's latest sample as a gyro reads it (body rates), no filter."""

    def __init__(self):
        """Nothing measured yet."""
        self.att, self.rate = [0.0, 0.0, 0.0], (0.0, 0.0, 0.0)

    def update(self, att, rates, dt):
        """Take one sample: attitude [rad] and Euler rates [rad/s]."""
        self.att = list(att)
        self.rate = itf.euler_to_body_rates(att[0], att[1], *rates)


class FirmwareEstimate:
    """quad_stand.ino's imu_update on int16 samples: complementary filter, integrated yaw."""

    def __init__(self):
        """Start as mpu_begin leaves it at rest: level (the stand's start), yaw 0."""
        self.att = [0.0, 0.0, 0.0]
        self.rate = (0.0, 0.0, 0.0)

    def update(self, att, rates, dt):
        """One IMU period: the stand's measured attitude and Euler rates [rad, rad/s]."""
        regs = mpu_registers(att, rates)
        acc = regs[:3]
        self.rate = tuple(g * GYRO_RAD_S_PER_LSB for g in regs[3:])
        acc_roll = math.atan2(acc[1], acc[2])
        acc_pitch = math.atan2(-acc[0], math.hypot(acc[1], acc[2]))
        droll, dpitch, dyaw = itf.body_to_euler_rates(self.att[0], self.att[1], *self.rate)
        a = TAU_S / (TAU_S + dt)
        self.att[0] = a * (self.att[0] + droll * dt) + (1.0 - a) * acc_roll
        self.att[1] = a * (self.att[1] + dpitch * dt) + (1.0 - a) * acc_pitch
        self.att[2] = math.remainder(self.att[2] + dyaw * dt, 2.0 * math.pi)


def _resolve(value, step):
    return round(value / step) * step


def fly(variant, params, scenario, plant_params, seed, effects=(), noise=True,
        imu_age_s=IMU_AGE_S):
    """
    Fly one episode with `effects` (names of EFFECTS) on; return {axis iae..., 'J'}.

    noise False: the scenario's stand without sensor noise (bias and delay stay); imu_age_s
    (firmware, sensor_200hz): how long before the firmware's read the MPU's registers were set
    (0 to 5 ms: the phase of the firmware's IMU schedule against fil_board's, set at boot).
    """
    unknown = set(effects) - set(EFFECTS)
    if unknown:
        raise ValueError(f'unknown effect(s) {sorted(unknown)}; known: {", ".join(EFFECTS)}.')
    pp = dict(scenario.plant_params(plant_params), rate_hz=scenario.rate_hz)
    pp['sensor.seed'] = int(seed)
    pp['sensor.noise'] = bool(noise) and bool(pp.get('sensor.noise', True))
    stand = Stand(pp, n=1)
    law = AttitudeLaw(variant, {k: v for k, v in params.items() if k != 'variant'},
                      rate_hz=scenario.rate_hz)
    t = scenario.sample_times()
    R = scenario.setpoints(t)
    n_sub = stand.substeps_per_step
    delay = int(round(LINK_DELAY_S / stand.h)) if 'link_delay' in effects else 0
    mpu_every = int(round(MPU_PERIOD_S / stand.h))
    fw = FirmwareEstimate() if 'firmware' in effects else (
        LatestSample() if 'sensor_200hz' in effects else None)
    regs = None
    if fw is not None:
        regs = tuple(v[0] for v in stand.measure())
        fw.update(*regs, MPU_PERIOD_S)
    # the firmware reads the MPU's registers imu_age_s after fil_board set them (its own 5 ms
    # schedule runs at a phase of its boot, not fil_board's)
    age = int(round(imu_age_s / stand.h)) % mpu_every

    def boundary(g):
        nonlocal regs
        if fw is None:
            return
        if g % mpu_every == (mpu_every - age) % mpu_every and g:
            regs = tuple(v[0] for v in stand.measure())
        if g % mpu_every == 0 and g:
            fw.update(*regs, MPU_PERIOD_S)
    esc_held = np.asarray(law.stop_command(), dtype=float).reshape(4)
    Y = np.empty((len(t), 3))
    for k in range(len(t)):
        boundary(k * n_sub)
        if fw is None:
            att, rates = (v[0] for v in stand.measure())
        else:
            att, rates = tuple(fw.att), fw.rate     # the board sends body rates
        if 'telemetry' in effects:
            att = [_resolve(a, 1e-4) for a in att]
            rates = [_resolve(w, 1e-3) for w in rates]
        if fw is None and 'body_rates' in effects:
            rates = itf.euler_to_body_rates(att[0], att[1], *rates)
        elif fw is not None and 'body_rates' not in effects:
            rates = itf.body_to_euler_rates(att[0], att[1], *rates)
        y = itf.quaternion_to_euler(*itf.euler_to_quaternion(*att))     # /attitude's quaternion
        Y[k] = y
        esc = np.array(law.step(R[k], y, rates)[0], dtype=float)   # (a copy: the law reuses it)
        if 'esc_us' in effects:
            esc = np.round(np.round(esc) * 2.0) / 2.0
        for j in range(n_sub):
            if j:
                boundary(k * n_sub + j)
            stand.advance(esc if j >= delay else esc_held, n_substeps=1)
        esc_held = esc
    err = np.angle(np.exp(1j * (R - Y)))
    m = axis_metrics(err, scenario.dt)
    out = {axis: float(m['iae_deg_s'][i]) for i, axis in enumerate(report.AXES)}
    out['J'] = float(sum(out[a] for a in report.AXES))
    return out


ROWS = (('none', ()),) + tuple((e, (e,)) for e in EFFECTS) + (
    ('sensor_200hz + link_delay (the FIL loop\'s delays)', ('sensor_200hz', 'link_delay')),
    ('FIL (fixed): firmware + link_delay + esc_us + telemetry',
     ('firmware', 'link_delay', 'esc_us', 'telemetry')),
    ('FIL before the fix: the same + body_rates', tuple(e for e in EFFECTS
                                                        if e != 'sensor_200hz')))


def study(variants, seeds, scenario_name='pulse', plant_params=None, noise=True):
    """Return {row: {variant: {'J': [per seed], axis: [per seed]}}} over ROWS."""
    from quad_experiments.gains import gains
    from quad_experiments.seed_study import plant_file_params
    scenario = load_scenario(scenario_name)
    base = plant_file_params(plant_params)
    out = {}
    for name, effects in ROWS:
        out[name] = {}
        for v in variants:
            params = gains(v)[0]
            runs = [fly(v, params, scenario, base, s, effects, noise) for s in seeds]
            out[name][v] = {key: [r[key] for r in runs] for key in runs[0]}
    return out


def markdown(result, variants):
    """Return the table: J mean over the seeds per effect and variant, and the change vs none."""
    head = ['effect'] + [report.LABELS[v] for v in variants]
    lines = ['| ' + ' | '.join(head) + ' |', '|' + '---|' * len(head)]
    base = {v: float(np.mean(result['none'][v]['J'])) for v in variants}
    for name in result:
        cells = []
        for v in variants:
            j = float(np.mean(result[name][v]['J']))
            cells.append(f'{j:.2f}' if name == 'none' else
                         f'{j:.2f} ({100.0 * (j / base[v] - 1.0):+.1f} %)')
        lines.append('| ' + ' | '.join([name] + cells) + ' |')
    return '\n'.join(lines)


def main(argv=None):
    """Run the study, print the table, write --out."""
    ap = argparse.ArgumentParser(prog='python -m quad_experiments.fil_causes',
                                 description=__doc__.strip().splitlines()[0])
    ap.add_argument('--variants', default=','.join(report.ALL_VARIANTS))
    ap.add_argument('--seeds', type=int, default=1, help='held-out noise seeds from 1000')
    ap.add_argument('--scenario', default='pulse')
    ap.add_argument('--no-noise', action='store_true',
                    help='the stand without sensor noise (what the dynamics alone change)')
    ap.add_argument('--out', type=Path, default=None, help='JSON file to write')
    args = ap.parse_args(sys.argv[1:] if argv is None else argv)
    variants = [v for v in args.variants.split(',') if v]
    if not variants or set(variants) - set(report.ALL_VARIANTS):
        ap.error(f'--variants takes some of {", ".join(report.ALL_VARIANTS)}.')
    seeds = list(range(DEMO_SEED, DEMO_SEED + max(1, args.seeds)))
    result = study(variants, seeds, args.scenario, noise=not args.no_noise)
    print(markdown(result, variants))
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps({'scenario': args.scenario, 'seeds': seeds,
                                        'noise': not args.no_noise,
                                        'result': result}, indent=1) + '\n')
    return 0


if __name__ == '__main__':
    sys.exit(main())
