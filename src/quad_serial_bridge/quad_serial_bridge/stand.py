"""
Adapter from the virtual Arduino to the stand model of quad_plant_sim (one stand).

The virtual Arduino needs four calls: reset(attitude0), advance(esc_us, dt_s) and
measure() -> (attitude [rad], rates [rad/s]). They are built on quad_plant_sim's own API:
its `Stand` wrapper class when it has one, else its batch kernels (pack_plant,
initial_state, plant_advance) with a batch of one. No dynamics are written here.
"""
import numpy as np

SUBSTEP_S = 0.001   # RK4 step of the stand model (DESIGN.md section 5)


class StandAdapter:
    """One noise-free stand of quad_plant_sim, advanced with held ESC pulse widths [us]."""

    def __init__(self, params=None, attitude0=(0.0, 0.0, 0.0)):
        """Build the model from a quad_plant_sim parameter dict (defaults when None)."""
        from quad_plant_sim import model
        self._model = model
        self._params = dict(params or {})
        self._attitude0 = np.asarray(attitude0, dtype=float).reshape(1, 3)
        self._wrapper = None
        if hasattr(model, 'Stand'):
            self._wrapper = model.Stand(self._params, n=1, seed=0)
        else:
            self._Pp = model.pack_plant(self._params, n=1)
        self.reset()

    def reset(self, attitude0=None):
        """Put the stand at rest at attitude0 [rad] (roll, pitch, yaw), rotors stopped."""
        if attitude0 is not None:
            self._attitude0 = np.asarray(attitude0, dtype=float).reshape(1, 3)
        if self._wrapper is not None:
            self._wrapper.reset()
            return
        self._X = self._model.initial_state(self._Pp, self._attitude0)

    def advance(self, esc_us, dt_s):
        """Advance by dt_s [s] with the four pulse widths esc_us [us] held."""
        esc = np.asarray(esc_us, dtype=float).reshape(1, 4)
        n = max(1, int(round(dt_s / SUBSTEP_S)))
        if self._wrapper is not None:
            self._wrapper.advance(esc)
            return
        self._model.plant_advance(self._Pp, self._X, esc, np.zeros((1, 3)), n, dt_s / n)

    def measure(self):
        """Return (roll, pitch, yaw) [rad] and (p, q, r) [rad/s] as two tuples of floats."""
        if self._wrapper is not None:
            att, rates = self._wrapper.measure()
            return tuple(float(v) for v in att[0]), tuple(float(v) for v in rates[0])
        m, x = self._model, self._X[0]
        att = (x[m.X_ROLL], x[m.X_PITCH], x[m.X_YAW])
        rates = (x[m.X_ROLL_RATE], x[m.X_PITCH_RATE], x[m.X_YAW_RATE])
        return tuple(float(v) for v in att), tuple(float(v) for v in rates)
