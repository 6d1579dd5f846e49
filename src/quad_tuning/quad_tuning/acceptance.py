"""
Acceptance of a tuned set on what the tuner never saw (DESIGN §7, "Tuned for a stand").

A set is written only if (`check`):
- on every member of the validation suite (config/suites/validation.yaml, disjoint from the
  training suite) its flight is finite, never touches a roll/pitch stop, never limit-cycles on
  any axis (yaw included: yaw has no stop to reveal it) and settles (`episode_checks`);
- it stays well-behaved over 10 minutes of pulses (quad_tuning.longrun.acceptance);
- for an adaptive variant, the same set with its adaptation switched off (every gamma = 0) is
  not better than it by more than the 95 % CI of the paired per-cycle IAE difference on that
  10-minute flight (`adaptation_check`): an adaptation that costs more than it gives is refused.

The flights are the nodes' own path (AttitudeLaw + Stand, quad_tuning.longrun.fly) on the true
attitude. The limit-cycle detector (`limit_cycle`) looks at the error after the settling time
of every hold (a stretch of constant setpoint of at least SETTLE_S + MIN_WINDOW_S): it counts
the crossings of a Schmitt trigger at +-HYSTERESIS_DEG around the stretch's mean error in its
second half; MIN_CROSSINGS alternating crossings (two periods of a sustained oscillation of
amplitude > HYSTERESIS_DEG) flag a limit cycle, with its amplitude and period. A decaying
transient crosses a few times early in the stretch and is not flagged; noise (0.02 deg on the
true attitude) never reaches the hysteresis. `settles`: over the last TAIL_S of every such
stretch, |error| <= SETTLE_TOL_DEG on every axis.
"""
import math

import numpy as np

from quad_scenarios import metrics

AXES = ('roll', 'pitch', 'yaw')
SETTLE_S = 3.0            # [s] after a setpoint change before the oscillation/settling checks
MIN_WINDOW_S = 2.0        # [s] a hold shorter than SETTLE_S + this is not checked
HYSTERESIS_DEG = 0.5      # [deg] Schmitt trigger around the mean error
MIN_CROSSINGS = 4         # alternating crossings in the window's second half: two periods
SETTLE_TOL_DEG = 2.0      # [deg] |error| bound over the last TAIL_S of a hold
TAIL_S = 1.0              # [s]
STOP_DEG = math.degrees(metrics.STOP_ANGLE_RAD - metrics.STOP_MARGIN_RAD)   # 34.5 deg


def hold_windows(r_axis, dt, settle_s=SETTLE_S, min_window_s=MIN_WINDOW_S):
    """Return [(a, b)] sample ranges from settle_s after each setpoint change to the next one."""
    r_axis = np.asarray(r_axis, dtype=float)
    change = np.flatnonzero(np.abs(np.diff(r_axis)) > 1e-12) + 1
    starts = np.r_[0, change]
    ends = np.r_[change, len(r_axis)]
    skip = int(round(settle_s / dt))
    need = int(round((settle_s + min_window_s) / dt))
    return [(int(a + skip), int(b)) for a, b in zip(starts, ends) if b - a >= need]


def limit_cycle(err_deg, dt, hysteresis_deg=HYSTERESIS_DEG, min_crossings=MIN_CROSSINGS):
    """
    Return None or {'amplitude_deg', 'period_s', 'crossings'} of a sustained oscillation.

    err_deg [n]: the error over one window (already past the settling time). Its second half
    is taken about the half's mean; a crossing is a move from below -h to above +h or back
    (Schmitt trigger); `min_crossings` of them flag an oscillation. The amplitude is half the
    peak-to-peak of that half; the period is twice the mean time between crossings.
    """
    e = np.asarray(err_deg, dtype=float)
    e = e[len(e) // 2:]
    if e.size < 2:
        return None
    e = e - e.mean()
    state, times = 0, []
    for k, v in enumerate(e):
        if v > hysteresis_deg and state <= 0:
            if state < 0:
                times.append(k)
            state = 1
        elif v < -hysteresis_deg and state >= 0:
            if state > 0:
                times.append(k)
            state = -1
    if len(times) < min_crossings:
        return None
    period = 2.0 * float(np.mean(np.diff(times))) * dt if len(times) > 1 else float('nan')
    return {'amplitude_deg': 0.5 * float(e.max() - e.min()), 'period_s': period,
            'crossings': len(times)}


def episode_checks(run, stop_until_s=0.0):
    """
    Return {'ok': bool, 'reasons': [str], ...} of one flight (longrun.fly's dict).

    Finite, off the stops (from `stop_until_s` on: the member's gust pins the stand before it),
    no limit cycle on any axis after the settling time, settled within SETTLE_TOL_DEG over the
    last TAIL_S of every hold.
    """
    dt = float(run['dt'])
    y, r = np.asarray(run['y_true']), np.asarray(run['r'])
    reasons = []
    if not (np.all(np.isfinite(y)) and np.all(np.isfinite(run['esc']))):
        return {'ok': False, 'reasons': ['non-finite flight']}
    judged = y[int(round(stop_until_s / dt)):, :2]
    peak = float(np.degrees(np.max(np.abs(judged)))) if len(judged) else 0.0
    if peak >= STOP_DEG:
        after = f' after t = {stop_until_s:g} s' if stop_until_s > 0.0 else ''
        reasons.append(f'touches a stop{after} (|roll/pitch| up to {peak:.1f} deg)')
    err = r - y
    err[:, 2] = (err[:, 2] + np.pi) % (2.0 * np.pi) - np.pi
    err = np.degrees(err)
    tail = int(round(TAIL_S / dt))
    worst_settle = 0.0
    for j, axis in enumerate(AXES):
        for a, b in hold_windows(r[:, j], dt):
            lc = limit_cycle(err[a:b, j], dt)
            if lc is not None:
                reasons.append(f'{axis} limit cycle at t = {a * dt:.1f}-{b * dt:.1f} s '
                               f'(amplitude {lc["amplitude_deg"]:.2f} deg, period '
                               f'{lc["period_s"]:.2f} s)')
                break
        for a, b in hold_windows(r[:, j], dt):
            off = float(np.max(np.abs(err[b - tail:b, j])))
            worst_settle = max(worst_settle, off)
            if off > SETTLE_TOL_DEG:
                reasons.append(f'{axis} does not settle by t = {b * dt:.1f} s (|error| up to '
                               f'{off:.2f} deg in the last {TAIL_S:g} s)')
                break
    return {'ok': not reasons, 'reasons': reasons, 'peak_roll_pitch_deg': peak,
            'worst_settle_error_deg': worst_settle,
            'iae_deg_s': float(np.sum(np.abs(err)) * dt)}


INTEGRAL_GAINS = ('k2', 'k21', 'k22', 'pid_ki')   # every variant's integral gains (design.py)
PINNED_DEG = 30.0         # [deg] an axis beyond this just before the release was pinned there
FINAL_S = 3.0             # [s] the final level is the mean over the flight's last FINAL_S


def without_integral(params):
    """Return the same gains with every integral gain 0 (k2, k21, k22, pid_ki): nothing to wind."""
    return {k: (0.0 if str(k).split('.')[-1] in INTEGRAL_GAINS else x)
            for k, x in params.items()}


def return_undershoot(run, release_s):
    """
    Return the worst undershoot [deg] after a release from a stop, over roll and pitch.

    An axis counts if it sat beyond PINNED_DEG before `release_s` (the member's stop_until_s:
    the gust is over by then); its undershoot is how far it passes its final level (mean over
    the last FINAL_S) on the other side after the last sample beyond PINNED_DEG (0 if it never
    does). 0.0 if no axis was pinned.
    """
    dt = float(run['dt'])
    y = np.degrees(np.asarray(run['y_true'])[:, :2])
    k = min(int(round(release_s / dt)), len(y))
    final = y[-int(round(FINAL_S / dt)):].mean(axis=0)
    worst = 0.0
    for j in range(2):
        pinned = np.flatnonzero(np.abs(y[:k, j]) >= PINNED_DEG)
        if pinned.size == 0:
            continue
        last = int(pinned[-1])
        side = math.copysign(1.0, y[last, j])
        worst = max(worst, float(np.max(side * (final[j] - y[last:, j]))))
    return worst


def windup_check(variant, params, member, plant_params, run, seed=None):
    """
    Return {'ok', 'undershoot_deg', 'undershoot_no_integral_deg', 'excess_deg', 'limit_deg'}.

    run: the set's own flight of `member` (longrun.fly); the same member is flown with
    `without_integral(params)` on the same seed and the undershoots after member.stop_until_s
    are compared: excess <= member.windup_excess_deg passes.
    """
    from .longrun import fly
    free = fly(variant, without_integral(params), member.scenario, plant_params, seed=seed)
    under = return_undershoot(run, member.stop_until_s)
    under_free = return_undershoot(free, member.stop_until_s)
    excess = under - under_free
    return {'ok': bool(excess <= member.windup_excess_deg), 'undershoot_deg': under,
            'undershoot_no_integral_deg': under_free, 'excess_deg': excess,
            'limit_deg': float(member.windup_excess_deg)}


def validate(variant, params, suite='validation', plant_params=None, seed=None):
    """
    Fly `params` on every member of the validation suite; return the per-member verdicts.

    Returns {'suite': Suite.describe(), 'ok': bool, 'members': {label: episode_checks},
    'reasons': ['<label>: <reason>', ...]}. seed: the sensor noise seed of every flight.
    """
    from .batch_eval import default_plant_params
    from .longrun import fly
    from .suite import load_suite
    s = load_suite(suite) if isinstance(suite, str) else suite
    base = default_plant_params() if plant_params is None else plant_params
    members, reasons = {}, []
    for m in s.members:
        plant = m.plant_params(base)
        run = fly(variant, params, m.scenario, plant, seed=seed)
        got = episode_checks(run, m.stop_until_s)
        if m.windup_excess_deg is not None:
            w = windup_check(variant, params, m, plant, run, seed=seed)
            got['windup'] = w
            if not w['ok']:
                got['ok'] = False
                got['reasons'].append(
                    f'winds up: the return from the stop undershoots {w["undershoot_deg"]:.1f} '
                    f'deg, {w["excess_deg"]:.1f} deg more than without integral action (limit '
                    f'{w["limit_deg"]:g} deg)')
        members[m.label] = got
        reasons += [f'{m.label}: {why}' for why in got['reasons']]
    return {'suite': s.describe(), 'ok': not reasons, 'members': members, 'reasons': reasons}


def adaptation_off(params):
    """Return a copy of controller `params` with every adaptation rate gamma set to 0."""
    out = dict(params)
    for axis in AXES:
        out[f'{axis}.gamma_p'] = 0.0
        out[f'{axis}.gamma_d'] = 0.0
    return out


def adaptation_check(variant, params, on_run, plant_params=None, seed=None,
                     scenario='pulse_10min'):
    """
    Return {'ok', 'mean_diff_deg_s', 'ci95_half', ...}: gamma = 0 better beyond the CI or not.

    on_run: longrun.summary of the set's own 10-minute flight (its per-cycle IAE). The same
    flight with gamma = 0 (same seed) gives paired per-cycle IAE; d = IAE(set) - IAE(gamma=0)
    per cycle. The set fails if mean(d) > the 95 % CI half-width of mean(d) (1.96 s/sqrt(C)).
    """
    from .longrun import acceptance
    off = acceptance(variant, adaptation_off(params), scenario, plant_params, seed=seed)
    a = np.asarray(on_run['cycle_iae_deg_s'], dtype=float)
    b = np.asarray(off['cycle_iae_deg_s'], dtype=float)
    d = a - b
    half = float(1.96 * d.std(ddof=1) / math.sqrt(d.size)) if d.size > 1 else float('inf')
    mean = float(d.mean())
    return {'ok': bool(mean <= half), 'mean_diff_deg_s': mean, 'ci95_half': half,
            'iae_set_deg_s': float(a.sum()), 'iae_gamma0_deg_s': float(b.sum())}
