"""
Identification where the truth is known: a drawn stand, flown, recorded, identified, compared.

`validate(seed, folder)` draws a stand (flight.random_stand), flies config/scenarios/identify.yaml
on it with the PID preset, writes the bag, identifies it through the command-line path and
returns the errors: relative for inertias, motor constant, friction and noise, absolute for the
CG height, and the replay: the same scenario flown closed loop (noise off) on the twin and on
the true stand, RMS of the true-attitude difference over the three axes [deg].
"""
import time
from pathlib import Path

import numpy as np

from . import fit
from .flight import fly, fly_to_bag, random_stand
from .params_file import controller_params, load_plant_params

RELATIVE = fit.INERTIAS + ('model.motor_torque_constant',) + fit.VISCOUS + fit.COULOMB
NOISE = ('sensor.attitude_noise_std', 'sensor.rate_noise_std')


def replay_rms_deg(truth, twin, scenario='identify', controller='pid'):
    """Return the RMS [deg] of twin - truth true attitude, both flown closed loop, noise off."""
    from quad_scenarios.scenario import load_scenario
    sc = load_scenario(scenario)
    variant, gains = controller_params(controller)
    a = fly(sc, truth, gains, variant, noise=False)['true']
    b = fly(sc, twin, gains, variant, noise=False)['true']
    d = b - a
    d[:, 2] = np.angle(np.exp(1j * d[:, 2]))
    return float(np.degrees(np.sqrt(np.mean(d ** 2))))


def validate(seed, folder, extra_args=()):
    """Return {'errors': {name: error}, 'replay_rms_deg', 'identify_seconds', 'twin'} of a seed."""
    from quad_plant_sim.params import resolve
    from .cli import build_parser, run
    folder = Path(folder)
    truth = random_stand(seed)
    bag = folder / f'stand{seed}'
    fly_to_bag(bag, 'identify', truth, 'pid')
    out = folder / f'plant_sim.stand{seed}.yaml'
    args = build_parser().parse_args([str(bag), '--out', str(out), '--quiet', *extra_args])
    start = time.monotonic()
    report = run(args, 'validation')
    seconds = time.monotonic() - start
    twin = load_plant_params(out)
    t, w = resolve(truth), resolve(twin)
    errors = {n: w[n] / t[n] - 1.0 for n in RELATIVE + NOISE}
    errors['stand.cg_height'] = w['stand.cg_height'] - t['stand.cg_height']
    errors['sensor.delay_samples'] = w['sensor.delay_samples'] - t['sensor.delay_samples']
    return {'errors': errors, 'replay_rms_deg': replay_rms_deg(truth, twin),
            'replay_pulse_rms_deg': replay_rms_deg(truth, twin, 'pulse'),
            'identify_seconds': seconds, 'twin': twin, 'truth': truth, 'report': report}
