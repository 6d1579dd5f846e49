"""
Adapter from the virtual Arduino to the stand model of quad_plant_sim (one stand).

The virtual Arduino needs reset(), advance(esc_us, n_substeps) and measure() -> (attitude
[rad], rates [rad/s]). They are quad_plant_sim.stand.Stand with a batch of one: the same
dynamics (RK4 at 1 kHz), sensor model (noise, bias, vibration, one sample of delay) and
parameters (config/plant_sim.yaml keys, e.g. {'sensor.noise': False}) as plant_sim, so the
virtual stand and plant_sim differ only in the link. No dynamics are written here.
"""
from pathlib import Path

import yaml


def load_plant_file(path):
    """Return the plant parameters of a plant_sim ROS parameter file (node keys dropped)."""
    doc = yaml.safe_load(Path(path).read_text()) or {}
    for key in ('plant_sim', '/plant_sim', '/**'):
        if isinstance(doc.get(key), dict) and 'ros__parameters' in doc[key]:
            # Keep the stand's parameters (groups and known names); node-only settings such as
            # mode and lockstep_* belong to plant_sim, not to the stand model.
            from quad_plant_sim.params import BY_NAME
            return {k: v for k, v in doc[key]['ros__parameters'].items()
                    if isinstance(v, dict) or k in BY_NAME}
    raise ValueError(f'{path} has no `plant_sim: ros__parameters:` section.')


class StandAdapter:
    """One stand of quad_plant_sim, advanced with ESC pulse widths [us] held per piece."""

    def __init__(self, params=None, attitude0=None, reversed_motors=()):
        """
        Build the stand from plant parameters (defaults when None); attitude0 [rad] wins.

        reversed_motors: motors 1..4 that spin the wrong way (a wiring fault): their thrust and
        drag reaction torques act with the opposite sign (a propeller pushing down).
        """
        from quad_plant_sim.params import resolve
        from quad_plant_sim.stand import Stand
        self._stand = Stand(params or {}, n=1)
        values = resolve(params or {})
        lb = values['model.arm_length'] * values['model.thrust_constant']
        d = values['model.drag_constant']
        # Torque per w^2 of each motor (Eqs. 4-6): roll L b (w4^2 - w2^2), pitch L b (w3^2 -
        # w1^2), yaw d (w1^2 - w2^2 + w3^2 - w4^2).
        self._torque_per_w2 = ((0.0, -lb, d), (-lb, 0.0, -d), (0.0, lb, d), (lb, 0.0, -d))
        for m in reversed_motors:
            if m not in (1, 2, 3, 4):
                raise ValueError(f'reversed motor {m} does not exist: motors are 1..4.')
        self.reversed_motors = tuple(sorted(set(reversed_motors)))
        self.substep_s = self._stand.h
        self.substeps_per_step = self._stand.substeps_per_step
        self._attitude0 = None if attitude0 is None else tuple(float(a) for a in attitude0)
        self.reset()

    def reset(self):
        """Put the stand at rest at its initial attitude, rotors stopped, noise restarted."""
        self._stand.reset(self._attitude0)

    @property
    def time_s(self):
        """Return the simulated time [s] since reset."""
        return self._stand.time

    def advance(self, esc_us, n_substeps=None):
        """Advance n_substeps RK4 steps (default one 50 Hz period) with esc_us [us] held."""
        n = self.substeps_per_step if n_substeps is None else n_substeps
        if not self.reversed_motors:
            self._stand.advance(esc_us, n_substeps=n)
            return
        for _ in range(n):      # the reversal torque follows the rotor speed, sub-step by sub-step
            w2 = self._stand.rotor_speeds()[0] ** 2
            extra = [0.0, 0.0, 0.0]
            for m in self.reversed_motors:
                for k in range(3):
                    extra[k] -= 2.0 * self._torque_per_w2[m - 1][k] * w2[m - 1]
            self._stand.advance(esc_us, n_substeps=1, extra_torque=extra)

    def measure(self):
        """Return (roll, pitch, yaw) [rad] and (p, q, r) [rad/s] as two tuples of floats."""
        att, rates = self._stand.measure()
        return tuple(float(v) for v in att[0]), tuple(float(v) for v in rates[0])
