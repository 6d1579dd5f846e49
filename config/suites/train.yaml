# The training suite of the default (robust) tuning protocol (DESIGN §7, "Tuned for a stand";
# python -m quad_tuning.tune; docs/tuning.md). Every candidate flies every member with every
# training noise seed; its cost is the sum over the members of the mean over the seeds of
# Eq. (38) [deg s] (why a sum: docs/tuning.md).
#
# plants: perturbations of the stand being tuned for (config/plant_sim.yaml or --plant-params),
# relative to it: inertia_scale (ixx, iyy, izz), motor_constant_scale (K_tm and K_em),
# battery_v [V], extra_delay_samples (loop delay added to sensor.delay_samples), set (any flat
# plant parameter). The ensemble spans the corners of inertia +-30 %, motor constant +-15 %,
# battery 14.8-16.8 V and 0-1 sample of extra delay: the fast corner (light, strong motors, full
# battery) with and without the extra sample, the slow one (heavy, weak motors, empty battery)
# with it. And a delay margin: the stand itself with 2 extra samples (one beyond the ensemble),
# because no set tuned on 0-1 extra sample passed the validation's +2 members (measured,
# docs/tuning.md "The delay margin"): a margin the tuner never sees is one it does not keep.
description: steps of both signs per axis, sines, a constant torque, a plant ensemble, a delay margin
plants:
  nominal: {}
  fast: {inertia_scale: 0.7, motor_constant_scale: 1.15, battery_v: 16.8}
  fast_late: {inertia_scale: 0.7, motor_constant_scale: 1.15, battery_v: 16.8,
              extra_delay_samples: 1}
  slow_late: {inertia_scale: 1.3, motor_constant_scale: 0.85, battery_v: 14.8,
              extra_delay_samples: 1}
  late2: {extra_delay_samples: 2}
members:
  - {scenario: steps, plant: nominal}
  - {scenario: track, plant: nominal}
  - {scenario: hold_torque, plant: nominal}
  - {scenario: steps, plant: fast_late}
  - {scenario: steps, plant: slow_late}
  - {scenario: track, plant: fast}
  - {scenario: steps, plant: late2}
