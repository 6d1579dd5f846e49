"""
The held-out seed study: every variant's gains flown on noise seeds the tuner never uses.

The tuner trains on seeds 1..K of its own stream (and the committed protocol on seed 0); the
study uses HELD_OUT_FIRST = 1000 onwards, a range no tuning run reaches. A seed is the stand's
`sensor.seed` (config/plant_sim.yaml): the same seed on /plant_sim flies the same episode in
the graph. Each (variant, seed) is one row of `episode_metrics`, which returns the measured and
the true-attitude metrics; the noise-free cost is one more row with the noise off.
"""
from dataclasses import dataclass

import numpy as np

from quad_attitude_control import packing
from quad_plant_sim.stand import Stand
from quad_scenarios import metrics
from quad_scenarios.scenario import load_scenario
from quad_tuning import batch_eval

from . import episode_metrics as em

HELD_OUT_FIRST = 1000      # first held-out noise seed; the tuner's seeds stay below it
DEFAULT_SEEDS = 30         # DESIGN §6: >= 30 held-out seeds


def held_out_seeds(n=DEFAULT_SEEDS, first=HELD_OUT_FIRST):
    """Return the held-out seeds first..first+n-1 (n >= 2, first >= HELD_OUT_FIRST)."""
    if n < 2:
        raise ValueError(f'a seed study needs at least 2 seeds (got {n}); use --seeds 30.')
    if first < HELD_OUT_FIRST:
        raise ValueError(f'held-out seeds start at {HELD_OUT_FIRST} (the tuner uses the seeds '
                         f'below it); got {first}.')
    return list(range(first, first + n))


@dataclass
class Stands:
    """The stacked start state of one scenario's stand for several noise seeds."""

    Pp: np.ndarray
    Dp: np.ndarray
    X: np.ndarray
    S: np.ndarray
    rng: np.ndarray
    n_sub: int
    h: float


def scenario_stand_params(scenario, plant_params, noise=None):
    """Return the flat plant parameters of a scenario's stand (as batch_eval.Episodes merges)."""
    if plant_params is None:
        plant_params = batch_eval.default_plant_params()
    params = scenario.plant_params(plant_params)
    params['rate_hz'] = scenario.rate_hz
    if noise is not None:
        params['sensor.noise'] = bool(noise)
    return params


def seed_stands(params, seeds):
    """Return Stands: the stand of `params` (flat names) once per seed (its sensor.seed)."""
    stands = [Stand(dict(params, **{'sensor.seed': int(s)}), n=1) for s in seeds]
    first = stands[0]
    cat = lambda name: np.ascontiguousarray(  # noqa: E731
        np.concatenate([getattr(s, name) for s in stands]))
    return Stands(cat('Pp'), cat('Dp'), cat('X'), cat('S'), cat('rng'),
                  first.substeps_per_step, first.h)


class SeedStudy:
    """One scenario + stand over a list of noise seeds; flies packed controllers on each."""

    def __init__(self, scenario='pulse', plant_params=None, seeds=None, roundtrip=True):
        """Load the scenario and stack its stand for every seed (default: held_out_seeds())."""
        self.scenario = load_scenario(scenario) if isinstance(scenario, str) else scenario
        self.seeds = list(held_out_seeds() if seeds is None else seeds)
        self.params = scenario_stand_params(self.scenario, plant_params)
        self.noisy = bool(self.params.get('sensor.noise', True))
        self.stands = seed_stands(self.params, self.seeds)
        self.clean = seed_stands(dict(self.params, **{'sensor.noise': False}), self.seeds[:1])
        self.R = np.ascontiguousarray(self.scenario.setpoints(self.scenario.sample_times()))
        self.ts = self.scenario.dt
        self.roundtrip = bool(roundtrip)
        self.stop_rad = float(metrics.STOP_ANGLE_RAD - metrics.STOP_MARGIN_RAD)
        self.max_on_stop = metrics.MAX_TIME_ON_STOP_S / self.ts + 1e-9

    def fly(self, variant_id, P, stands):
        """Return (J [N], status [N], metrics [N, 2, 3, 3]): row i is P[i] on stand i."""
        n = P.shape[0]
        J = np.empty(n)
        status = np.zeros(n, dtype=np.int64)
        out = np.zeros((n, 2, 3, 3))
        em.episode_metrics(variant_id, np.ascontiguousarray(P), stands.Pp, stands.Dp, stands.X,
                           stands.S, stands.rng, self.R, stands.n_sub, stands.h, self.ts,
                           self.stop_rad, self.max_on_stop, 10, em.BLOCK, self.roundtrip, J,
                           status, out)
        return J, status, out

    def run(self, variant, params):
        """
        Return one variant's study: per-seed arrays and the noise-free episode.

        {'seeds', 'J' [S] (measured, Eq. 38) [deg s], 'J_true' [S] [deg s], 'status' [S],
        'metrics' [S, 2, 3, 3] (episode_metrics' layout), 'J_noise_free' [deg s],
        'metrics_noise_free' [2, 3, 3]}.
        """
        row = dict(params, rate_hz=self.scenario.rate_hz)
        row.pop('variant', None)
        vid, P1 = packing.pack_params(variant, row)
        n = len(self.seeds)
        J, status, out = self.fly(vid, np.repeat(P1, n, axis=0), self.stands)
        Jc, _, outc = self.fly(vid, P1, self.clean)
        lost = np.isin(status, (batch_eval.ST_NONFINITE, batch_eval.ST_PINNED))
        J_true = np.where(lost, batch_eval.PENALTY, out[:, em.TRUE, em.IAE].sum(axis=1))
        return {'seeds': list(self.seeds), 'J': J, 'J_true': J_true, 'status': status,
                'metrics': out, 'J_noise_free': float(Jc[0]), 'metrics_noise_free': outc[0]}


def plant_file_params(path=None):
    """Return the plant parameters of a plant_sim parameter file (None: config/plant_sim.yaml)."""
    if path is None:
        return batch_eval.default_plant_params()
    from pathlib import Path

    from quad_plant_sim.params import BY_NAME
    from quad_tuning.outputs import load_parameter_file
    if not Path(path).is_file():
        raise FileNotFoundError(f'{path} does not exist; give a plant_sim parameter file such as '
                                'config/plant_sim.yaml or config/plant_profiles/noisy.yaml.')
    return {k: v for k, v in load_parameter_file(path, 'plant_sim').items() if k in BY_NAME}
