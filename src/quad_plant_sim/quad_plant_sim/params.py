"""
The stand model's parameters: one table of name, default, range, unit and description.

The node declares its ROS parameters from this table, `pack_plant` reads dicts keyed by these
names (flat dotted keys as in config/plant_sim.yaml, or nested dicts), and the packed array
column of each model constant is fixed here. SI units and radians throughout; Table 2 of the
paper gives the model constants marked "Table 2".
"""
from collections import namedtuple

Param = namedtuple('Param', 'name default low high unit description')

# Model constants that enter the packed array Pp (column order = order of this list).
# The four sensor noise terms are 0.1 x the former default (config/plant_profiles/noisy.yaml):
# the scale at which a held yaw on `pulse` gives the paper's Table 5 yaw MAE/RMSE
# (python -m quad_experiments.calibration; docs/noise_calibration.md).
PLANT_PARAMS = (
    Param('model.ixx', 0.007, 1e-5, 10.0, 'kg m^2', 'Inertia about x (roll), Table 2.'),
    Param('model.iyy', 0.007, 1e-5, 10.0, 'kg m^2', 'Inertia about y (pitch), Table 2.'),
    Param('model.izz', 0.012, 1e-5, 10.0, 'kg m^2', 'Inertia about z (yaw), Table 2.'),
    Param('model.arm_length', 0.17, 0.01, 2.0, 'm', 'Arm length L, Table 2.'),
    Param('model.mass', 0.68, 0.01, 20.0, 'kg', 'Mass m, Table 2 (enters with cg_height).'),
    Param('model.thrust_constant', 1.34e-5, 1e-9, 1e-2, 'N s^2', 'Thrust constant b, Table 2.'),
    Param('model.drag_constant', 5.8e-7, 1e-10, 1e-3, 'N m s^2', 'Drag constant d, Table 2.'),
    Param('model.rotor_inertia', 5.6e-5, 1e-8, 1e-2, 'kg m^2', 'Rotor inertia J_r, Table 2.'),
    Param('model.motor_torque_constant', 0.025, 1e-4, 1.0, 'N m/A', 'Motor K_tm, Table 2.'),
    Param('model.motor_back_emf_constant', 0.025, 1e-4, 1.0, 'V s/rad', 'Motor K_em, Table 2.'),
    Param('model.motor_resistance', 0.1, 1e-3, 100.0, 'ohm', 'Motor winding R_m, Table 2.'),
    Param('battery.voltage', 16.8, 1.0, 60.0, 'V', 'Battery voltage (4S full: 16.8 V).'),
    Param('esc.min_us', 1000.0, 500.0, 2500.0, 'us', 'ESC pulse width of zero duty.'),
    Param('esc.max_us', 2000.0, 500.0, 2500.0, 'us', 'ESC pulse width of full duty.'),
    Param('model.aero_drag_roll', 5.0e-4, 0.0, 1.0, 'N m s/rad',
          'Aerodynamic drag torque coefficient K_r about x (M_aero = K_r w, Eq. 10).'),
    Param('model.aero_drag_pitch', 5.0e-4, 0.0, 1.0, 'N m s/rad', 'Drag coefficient K_r about y.'),
    Param('model.aero_drag_yaw', 6.0e-4, 0.0, 1.0, 'N m s/rad', 'Drag coefficient K_r about z.'),
    Param('stand.viscous_friction_roll', 1.0e-3, 0.0, 1.0, 'N m s/rad', 'Pivot viscous, x.'),
    Param('stand.viscous_friction_pitch', 1.0e-3, 0.0, 1.0, 'N m s/rad', 'Pivot viscous, y.'),
    Param('stand.viscous_friction_yaw', 2.0e-3, 0.0, 1.0, 'N m s/rad', 'Pivot viscous, z.'),
    Param('stand.coulomb_friction_roll', 2.0e-3, 0.0, 1.0, 'N m', 'Pivot Coulomb, x.'),
    Param('stand.coulomb_friction_pitch', 2.0e-3, 0.0, 1.0, 'N m', 'Pivot Coulomb, y.'),
    Param('stand.coulomb_friction_yaw', 3.0e-3, 0.0, 1.0, 'N m', 'Pivot Coulomb, z.'),
    Param('stand.coulomb_smoothing_rate', 0.05, 1e-4, 10.0, 'rad/s',
          'Rate at which the smooth Coulomb term reaches 71 % of its magnitude.'),
    Param('stand.stop_angle', 0.6108652381980153, 0.01, 1.5, 'rad',
          'Roll/pitch hard stops at +-this angle (35 deg).'),
    Param('stand.cg_height', 0.0, -0.2, 0.2, 'm',
          'Centre of gravity above the pivot (0 = pivot at the CG, as in the paper).'),
    Param('model.gravity', 9.81, 0.0, 20.0, 'm/s^2', 'Gravity.'),
    Param('sensor.attitude_noise_std', 0.00035, 0.0, 0.5, 'rad', 'White noise on roll/pitch/yaw.'),
    Param('sensor.rate_noise_std', 0.002, 0.0, 5.0, 'rad/s', 'White noise on the rates.'),
    Param('sensor.attitude_bias_roll', 0.0, -0.5, 0.5, 'rad', 'Constant roll estimate bias.'),
    Param('sensor.attitude_bias_pitch', 0.0, -0.5, 0.5, 'rad', 'Constant pitch estimate bias.'),
    Param('sensor.attitude_bias_yaw', 0.0, -0.5, 0.5, 'rad', 'Constant yaw estimate bias.'),
    Param('sensor.vibration_attitude', 1.5e-6, 0.0, 1e-2, 'rad per rad/s',
          'Attitude vibration noise std per unit mean rotor speed.'),
    Param('sensor.vibration_rate', 3.0e-5, 0.0, 1e-1, 'rad/s per rad/s',
          'Rate vibration noise std per unit mean rotor speed.'),
    Param('sensor.delay_samples', 1, 0, 3, 'samples',
          'Samples of delay of the estimate (0-3; the Arduino link adds one).'),
    Param('sensor.noise', True, 0, 1, 'bool',
          'Noise and vibration on (1) or off (0, deterministic); bias and delay stay.'),
)

PLANT_INDEX = {p.name: i for i, p in enumerate(PLANT_PARAMS)}
NPP = len(PLANT_PARAMS)

# Everything else the stand wrapper and the node read (not packed into Pp).
OTHER_PARAMS = (
    Param('initial.roll', 0.0, -0.6108652381980153, 0.6108652381980153, 'rad', 'Initial roll.'),
    Param('initial.pitch', 0.0, -0.6108652381980153, 0.6108652381980153, 'rad', 'Initial pitch.'),
    Param('initial.yaw', 0.0, -3.141592653589793, 3.141592653589793, 'rad', 'Initial yaw.'),
    Param('integration.substep_s', 0.001, 1e-5, 0.02, 's', 'RK4 step (1 kHz).'),
    Param('rate_hz', 50.0, 1.0, 1000.0, 'Hz', 'Sample rate of /attitude and of control steps.'),
    Param('sensor.seed', 0, 0, 2**62, '', 'Seed of the sensor noise and the uncertainty draw.'),
    Param('uncertainty.relative', 0.0, 0.0, 0.5, '',
          'Draw mass, inertias and motor constants uniformly within +-this fraction.'),
    Param('disturbance.step_time_s', -1.0, -1.0, 1e6, 's', 'Time of a torque step (<0: none).'),
    Param('disturbance.step_torque_roll', 0.0, -5.0, 5.0, 'N m', 'Torque step about x.'),
    Param('disturbance.step_torque_pitch', 0.0, -5.0, 5.0, 'N m', 'Torque step about y.'),
    Param('disturbance.step_torque_yaw', 0.0, -5.0, 5.0, 'N m', 'Torque step about z.'),
    Param('disturbance.gust_start_s', -1.0, -1.0, 1e6, 's', 'Start of a 1-cos gust (<0: none).'),
    Param('disturbance.gust_duration_s', 1.0, 1e-3, 1e3, 's', 'Gust duration.'),
    Param('disturbance.gust_torque_roll', 0.0, -5.0, 5.0, 'N m', 'Gust peak torque about x.'),
    Param('disturbance.gust_torque_pitch', 0.0, -5.0, 5.0, 'N m', 'Gust peak torque about y.'),
    Param('disturbance.gust_torque_yaw', 0.0, -5.0, 5.0, 'N m', 'Gust peak torque about z.'),
)

ALL_PARAMS = PLANT_PARAMS + OTHER_PARAMS
BY_NAME = {p.name: p for p in ALL_PARAMS}

# Parameters drawn by `uncertainty.relative`.
UNCERTAIN = ('model.mass', 'model.ixx', 'model.iyy', 'model.izz', 'model.thrust_constant',
             'model.drag_constant', 'model.motor_torque_constant',
             'model.motor_back_emf_constant', 'model.motor_resistance')


def flatten(params, prefix=''):
    """Return a nested dict ({'model': {'ixx': ..}}) as flat dotted keys ({'model.ixx': ..})."""
    flat = {}
    for key, value in (params or {}).items():
        name = f'{prefix}{key}'
        if isinstance(value, dict):
            flat.update(flatten(value, name + '.'))
        else:
            flat[name] = value
    return flat


def resolve(params, ignore_unknown=False):
    """
    Return {name: float} of every parameter: defaults overridden by `params`, validated.

    Raises ValueError with one sentence for an unknown name, a non-number or a value out of
    range. Names not in the table are an error unless `ignore_unknown` (the node passes its
    own extra parameters such as `mode`).
    """
    flat = flatten(params)
    values = {p.name: float(p.default) for p in ALL_PARAMS}
    for name, value in flat.items():
        if name not in BY_NAME:
            if ignore_unknown:
                continue
            raise ValueError(f"Unknown plant parameter '{name}'; see config/plant_sim.yaml.")
        error = check(name, value)
        if error:
            raise ValueError(error)
        values[name] = float(value)
    if values['esc.max_us'] <= values['esc.min_us']:
        raise ValueError('esc.max_us must be larger than esc.min_us.')
    return values


def check(name, value):
    """Return '' if `value` is valid for parameter `name`, else a one-sentence reason."""
    p = BY_NAME[name]
    if isinstance(value, bool):
        value = float(value)
    if not isinstance(value, (int, float)) or value != value:
        return f'{name} must be a number [{p.unit}], got {value!r}.'
    if not p.low <= value <= p.high:
        return f'{name} = {value} is outside [{p.low}, {p.high}] {p.unit}.'
    return ''
