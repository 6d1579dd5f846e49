"""
`Stand`: a batch of simulated 3-DoF stands behind a small Python API.

Used by the plant_sim node (batch of one), the virtual Arduino and tests; the tuner calls the
numba kernels of `model`, `sensor` and `disturbance` directly inside its compiled loop.
"""
from numba import njit
import numpy as np

from . import model, sensor
from .disturbance import disturbance_at, pack_disturbance
from .params import resolve


class Stand:
    """N stands with one parameter dict (or a list of N dicts), seeded noise, RK4 at 1 kHz."""

    def __init__(self, params=None, n=1, seed=None, first=0):
        """
        Pack the parameters (config/plant_sim.yaml keys) of n stands; `seed` overrides.

        Stand k draws the noise of candidate first + k of a batch with the same seed.
        """
        self.first = int(first)
        rows = list(params) if isinstance(params, (list, tuple)) else [params or {}] * n
        self.n = len(rows)
        values = [resolve(row) for row in rows]
        first = values[0]
        self.seed = int(first['sensor.seed'] if seed is None else seed)
        self.h = first['integration.substep_s']
        self.rate_hz = first['rate_hz']
        self.substeps_per_step = max(1, int(round(1.0 / (self.rate_hz * self.h))))
        self.Pp = model.pack_plant(rows)
        relative = first['uncertainty.relative']
        if relative > 0.0:
            self.Pp = model.perturb_plant(self.Pp, relative, self.seed)
        self.Dp = pack_disturbance(rows)
        self.attitude0 = np.array(
            [[v['initial.roll'], v['initial.pitch'], v['initial.yaw']] for v in values])
        self._dist = np.zeros((self.n, 3))
        self.reset()

    def reset(self, attitude0=None):
        """Put every stand back at rest at its initial attitude [rad]; restart the noise."""
        if attitude0 is not None:
            self.attitude0 = np.broadcast_to(
                np.asarray(attitude0, dtype=np.float64), (self.n, 3)).copy()
        self.X = model.initial_state(self.Pp, self.attitude0)
        self.S = np.zeros((self.n, sensor.NS))
        sensor.sensor_reset(self.X, self.S)
        self.rng = sensor.init_rng(self.seed, self.n, self.first)

    @property
    def time(self):
        """Return the simulated time [s] since reset."""
        return float(self.X[0, model.X_TIME])

    def advance(self, esc_us, duration_s=None, n_substeps=None, extra_torque=None):
        """
        Integrate with esc_us [N, 4] or [4] [us] held for duration_s [s] or n_substeps steps.

        The disturbance torque is evaluated at the start and held over the call. Default: one
        control period (1/rate_hz). extra_torque [N, 3] or [3] [N m] is added to it (the
        virtual Arduino's reversed-motor fault).
        """
        if n_substeps is None:
            n_substeps = (self.substeps_per_step if duration_s is None
                          else int(round(duration_s / self.h)))
        if n_substeps <= 0:
            return
        esc = self._esc_array(esc_us)
        disturbance_at(self.Dp, self.time, self._dist)
        if extra_torque is not None:
            self._dist += extra_torque
        model.plant_advance(self.Pp, self.X, esc, self._dist, int(n_substeps), self.h)

    def step(self, esc_us):
        """
        Do advance(esc_us) over one control period, then return measure(): the lockstep step.

        The same kernels as the two calls, in one compiled call (the plant_sim node's lockstep
        loop pays the Python-to-numba dispatch once per sample instead of four times).
        """
        att = np.empty((self.n, 3))
        rates = np.empty((self.n, 3))
        _step_measure(self.Pp, self.Dp, self.X, self.S, self.rng, self._esc_array(esc_us),
                      self._dist, self.substeps_per_step, self.h, att, rates)
        return att, rates

    def _esc_array(self, esc_us):
        # esc_us [N, 4] or [4] as the kernels take it: float64 [N, 4], C-contiguous.
        if (isinstance(esc_us, np.ndarray) and esc_us.dtype == np.float64
                and esc_us.shape == (self.n, 4) and esc_us.flags.c_contiguous):
            return esc_us
        return np.ascontiguousarray(np.broadcast_to(
            np.asarray(esc_us, dtype=np.float64), (self.n, 4)))

    def measure(self):
        """Return the sensor sample (att[N, 3] [rad], rates[N, 3] [rad/s]) at the current time."""
        att = np.empty((self.n, 3))
        rates = np.empty((self.n, 3))
        sensor.sensor_sample(self.Pp, self.X, self.S, self.rng, att, rates)
        return att, rates

    def true_attitude(self):
        """Return the true (roll, pitch, yaw) [rad] of every stand, float64[N, 3]."""
        return self.X[:, [model.X_ROLL, model.X_PITCH, model.X_YAW]].copy()

    def true_rates(self):
        """Return the true rates (p, q, r) [rad/s] of every stand, float64[N, 3]."""
        return self.X[:, [model.X_ROLL_RATE, model.X_PITCH_RATE, model.X_YAW_RATE]].copy()

    def rotor_speeds(self):
        """Return the rotor speeds ω1..ω4 [rad/s], float64[N, 4]."""
        return self.X[:, model.X_W1:model.X_W4 + 1].copy()

    def hover_esc_us(self):
        """Return float64[N]: the equal ESC command [us] whose thrust is m g."""
        return model.hover_esc_us(self.Pp)


@njit(cache=True)
def _step_measure(Pp, Dp, X, S, rng, esc, dist, n_substeps, h, att, rates):
    # Stand.advance (one period, disturbance at its start) then Stand.measure.
    disturbance_at(Dp, X[0, model.X_TIME], dist)
    model.plant_advance(Pp, X, esc, dist, n_substeps, h)
    sensor.sensor_sample(Pp, X, S, rng, att, rates)
