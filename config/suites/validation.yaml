# The validation suite of the acceptance (DESIGN §7; quad_tuning.acceptance): disjoint from
# config/suites/train.yaml, never seen by the tuner. A tuned set is written only if on every
# member its flight is finite, never touches a stop, never limit-cycles (yaw included) and
# settles. Other manoeuvres (pulse, yaw_step, the torque step + gust of disturbance_step, the
# tilted start of hold, large steps, faster sines) and plants outside the training ensemble
# (inertia +-40 %, motor constant -20 % on 14.0 V, 2 more samples of loop delay on a heavy stand).
# The training suite's delay margin flies `steps` with 2 more samples on the stand itself; here
# the same delay flies other manoeuvres (pulse, yaw_step) and the heavy stand.
# saturating_gust: a 1 N m roll gust (5-11 s) pins the stand on its +35 deg stop by design;
# stop_until_s 11 judges the return: a set that winds up and slams onto the opposite stop fails;
# windup_excess_deg 2.5: its return may undershoot at most 2.5 deg more than the same gains
# without integral action (quad_tuning.acceptance.windup_check).
description: other manoeuvres, plants outside the training ensemble, a gust
plants:
  nominal: {}
  light: {inertia_scale: 0.6}
  heavy: {inertia_scale: 1.4}
  late2: {extra_delay_samples: 2}
  weak: {motor_constant_scale: 0.8, battery_v: 14.0}
  heavy_late2: {inertia_scale: 1.4, extra_delay_samples: 2}
members:
  - {scenario: pulse, plant: nominal}
  - {scenario: yaw_step, plant: nominal}
  - {scenario: disturbance_step, plant: nominal}
  - {scenario: hold, plant: nominal}
  - {scenario: steps_large, plant: nominal}
  - {scenario: track_fast, plant: nominal}
  - {scenario: pulse, plant: light}
  - {scenario: steps_large, plant: heavy}
  - {scenario: yaw_step, plant: late2}
  - {scenario: pulse, plant: late2}
  - {scenario: disturbance_step, plant: weak}
  - {scenario: yaw_step, plant: light}
  - {scenario: pulse, plant: heavy_late2}
  - {scenario: saturating_gust, plant: nominal, stop_until_s: 11.0, windup_excess_deg: 2.5}
