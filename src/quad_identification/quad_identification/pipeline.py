"""
From a Recording to identified parameters: noise, excitation check, fit per delay, refinement.

`identify(rec, base)` returns an Identification: the fitted parameters with 95 % CIs, the
sensor delay chosen (the one of lower residual), the noise levels measured on the hold, and
the fit itself (for the report). IdentifyError says which parameter or axis the recording
cannot determine and how to fix that.
"""
from dataclasses import dataclass

import numpy as np

from . import fit, kernels
from .recording import find_hold

AXES = ('roll', 'pitch', 'yaw')
MIN_RANGE_DEG = 2.0          # an axis that moved less than this was not excited
LAG_STEP = 4                 # lags='auto': the coarse grid's step [sub-steps]
NOISE_NAMES = ('sensor.attitude_noise_std', 'sensor.vibration_attitude',
               'sensor.rate_noise_std', 'sensor.vibration_rate')


class IdentifyError(ValueError):
    """The recording cannot determine what was asked (one sentence naming the fix)."""


@dataclass
class Identification:
    """What `identify` found: values and CIs [their units] by flat parameter name."""

    values: dict
    ci95: dict
    delay: int
    sigma: tuple                   # measured (attitude [rad], rate [rad/s]) noise on the hold
    hold: tuple                    # (first, end) samples of the hold, or None
    fit: fit.FitResult
    costs_by_delay: dict
    noise_params: dict
    mean_rotor_speed: float        # [rad/s] on the hold
    problem: fit.Problem = None
    lag: object = 0                # command lag chosen [sub-steps]: one value or one per sample
    costs_by_lag: dict = None      # normalised SSR of the short-window fit per candidate lag


def unwrap_gaps(angle):
    """
    Return `angle` [rad] unwrapped across its finite samples, NaN (a gap) kept in place.

    np.unwrap turns everything after the first NaN into NaN: a flight with one missing sample
    then "never moved" in yaw after it (a clean realtime flight was refused so, issue 26).
    """
    out = np.array(angle, dtype=float)
    ok = np.isfinite(out)
    out[ok] = np.unwrap(out[ok])
    return out


def diff_noise(rec, first, end):
    """Return (sigma_att, sigma_rate) from second differences of samples [first, end)."""
    def sigma(x):
        d2 = np.diff(x[first:end], 2, axis=0)
        d2 = d2[np.all(np.isfinite(d2), axis=1)]
        return float(np.sqrt(np.mean(d2 ** 2) / 6.0)) if len(d2) else np.nan
    att = rec.att.copy()
    att[:, 2] = unwrap_gaps(att[:, 2])
    return sigma(att), sigma(rec.rates)


def axis_ranges_deg(rec, end):
    """Return (attitude range, setpoint range or NaN) per axis [deg] over samples [0, end)."""
    att = rec.att[:end].copy()
    att[:, 2] = unwrap_gaps(att[:, 2])
    moved = np.degrees(np.nanmax(att, axis=0) - np.nanmin(att, axis=0))
    sp = rec.setpoint[:end]
    if np.all(np.isnan(sp)):
        return moved, np.full(3, np.nan)
    return moved, np.degrees(np.nanmax(sp, axis=0) - np.nanmin(sp, axis=0))


def check_excitation(rec, free, hold):
    """
    Raise IdentifyError when an axis the free parameters need was never excited.

    Excited: its setpoint varied (when the bag has setpoints) and it moved >= MIN_RANGE_DEG.
    """
    moved, commanded = axis_ranges_deg(rec, hold[0] if hold else rec.n)
    excited = (moved >= MIN_RANGE_DEG) & ~(commanded < 1.0)
    for j, axis in enumerate(AXES):
        needs = [n for n in free if fit.AXIS_OF.get(n) == j]
        if needs and not excited[j]:
            what = (f'its setpoint spanned {commanded[j]:.1f} deg' if commanded[j] < 1.0
                    else f'it moved {moved[j]:.2f} deg; the fit needs >= {MIN_RANGE_DEG:g}')
            raise IdentifyError(
                f'{axis} was never excited in {rec.source} ({what}): fly '
                'config/scenarios/identify.yaml, or keep the base values with --fix '
                f'{",".join(needs)}.')
    if 'stand.cg_height' in free and not (excited[0] or excited[1]):
        raise IdentifyError(f'neither roll nor pitch was excited in {rec.source}, so the CG '
                            'height cannot be found: fly config/scenarios/identify.yaml, or '
                            '--fix stand.cg_height.')


def _hold_residual_sigma(result, hold):
    """Return (sigma_att, sigma_rate) of the fit residuals in the windows inside the hold."""
    w = result.windows
    W = w.meas.shape[1]
    inside = (w.starts >= hold[0]) & (w.starts + W <= hold[1])
    if not inside.any():
        return None
    d = result.pred[inside] - w.meas[inside]
    d[..., 2] = np.angle(np.exp(1j * d[..., 2]))
    dof = W / max(W - 1.0, 1.0)          # each window's 6 states absorb one sample per channel
    return (float(np.sqrt(np.mean(d[..., :3] ** 2) * dof)),
            float(np.sqrt(np.mean(d[..., 3:] ** 2) * dof)))


def _noise_params(base, sigma, wbar):
    """Split the measured total noise into constant + vibration terms in the base's ratio."""
    out = {}
    for total, const, vib in ((sigma[0], NOISE_NAMES[0], NOISE_NAMES[1]),
                              (sigma[1], NOISE_NAMES[2], NOISE_NAMES[3])):
        b_const, b_vib = base[const], base[vib] * wbar
        share = b_const / (b_const + b_vib) if b_const + b_vib > 0 else 1.0
        out[const] = share * total
        out[vib] = (1.0 - share) * total / wbar if wbar > 0 else 0.0
    return out


def _check_identified(res):
    """
    Raise IdentifyError for parameters the recording leaves undetermined (95 % CI too wide).

    Inertias and the motor constant: CI wider than half the value. Friction: wider than the
    value and than its base value (a friction that is small but certain is a result: the twin
    then has little friction). CG height: wider than 1 cm.
    """
    bad = []
    for name, value, ci, scale in zip(res.names, res.values, res.ci95, res.scales):
        limit = 0.01 if name == 'stand.cg_height' else (
            max(abs(value), scale) if 'friction' in name else 0.5 * abs(value))
        if not np.isfinite(ci) or ci > limit:
            bad.append(f'{name} = {value:.3g} +- {ci:.2g}')
    if bad:
        raise IdentifyError('the recording cannot determine ' + '; '.join(bad)
                            + ' (95 % CI): fly config/scenarios/identify.yaml (longer or with '
                            'larger steps), or keep base values with --fix NAME,...')


def window_schedule(window_s):
    """Return the window lengths [s] of the continuation: 1 s, then doubling to window_s."""
    out = [min(1.0, window_s)]
    while out[-1] < window_s:
        out.append(min(2.0 * out[-1], window_s))
    return out


def carry_states(old, problem):
    """Return start states of `problem`'s windows from an older fit's simulated samples."""
    w = old.windows
    W = old.pred.shape[1]
    states = problem.states0()
    for i, a in enumerate(problem.win.starts):
        m = np.searchsorted(w.starts, a, side='right') - 1
        if m >= 0 and a - w.starts[m] < W:
            states[i] = old.pred[m, a - w.starts[m]]
    return states


def identify(rec, base, free=fit.FREE, window_s=4.0, delays=(0, 1), progress=None, lags=(0,)):
    """
    Return the Identification of Recording `rec` starting from resolved `base` values.

    lags: candidate command lags [sub-steps], each one value or one per sample (fit.Problem);
    the short windows choose among them as among the delays.

    Short windows first (robust from a poor start; they also choose the delay), then longer
    windows from that solution (more information on friction, which short windows leave to
    the window states; started from the short fit they do not fall into local minima), then
    one refit weighted with the noise measured on the hold.
    """
    hold = find_hold(rec)
    free = list(free)
    check_excitation(rec, free, hold)
    first, end = hold if hold else (0, rec.n)
    floor = (1e-5, 1e-4)
    sigma = tuple(max(s, f) if np.isfinite(s) else f * 100
                  for s, f in zip(diff_noise(rec, first, end), floor))
    schedule = window_schedule(window_s)

    def say(label):
        if progress:
            return lambda i, c, lam: progress(f'{label}: iteration {i}, cost {c:.6g}')
        return None

    results = {}

    def short_fit(d, i, lag):
        name = f', command lag {lag} sub-steps' if np.ndim(lag) == 0 else ''
        problem = fit.Problem(rec, base, free, schedule[0], d, sigma, lag=lag)
        results[d, i] = (problem, fit.solve(
            problem, max_iter=20, progress=say(f'delay {d}{name}, {schedule[0]:g} s')))

    if isinstance(lags, str) and lags == 'auto':
        # every LAG_STEP-th sub-step, then each one around the best (the cost is smooth in it)
        n_sub = fit.substeps_per_sample(rec.rate_hz, base)
        lags = tuple(range(n_sub))
        for d in delays:
            for i in range(0, n_sub, LAG_STEP):
                short_fit(d, i, i)
        d_best, i_best = min(results, key=lambda k: _norm(results[k][1]))
        for i in range(max(0, i_best - LAG_STEP + 1), min(n_sub, i_best + LAG_STEP)):
            if (d_best, i) not in results:
                short_fit(d_best, i, i)
    else:
        for i, lag in enumerate(lags):
            for d in delays:
                short_fit(d, i, lag)
    norm = {key: _norm(r) for key, (_, r) in results.items()}
    delay, best = min(norm, key=norm.get)
    lag = lags[best]
    problem, res = results[delay, best]
    for w in schedule[1:]:
        problem, res = _refit(rec, base, free, w, delay, sigma, res, say(f'{w:g} s windows'),
                              lag)
    if hold:
        measured = _hold_residual_sigma(res, hold)
        if measured:
            sigma = tuple(max(s, f) for s, f in zip(measured, floor))
            problem, res = _refit(rec, base, free, schedule[-1], delay, sigma, res,
                                  say('weighted by the hold noise'), lag)
    _check_identified(res)
    values = dict(zip(res.names, res.values))
    full = dict(base, **values)
    wbar = _mean_rotor_speed(problem, full, first, end)
    noise = _noise_params(base, sigma, wbar)
    by_delay = {d: min(r.ssr for (dd, _), (_, r) in results.items() if dd == d) for d in delays}
    by_lag = {int(lags[i]) if np.ndim(lags[i]) == 0 else i:
              min(c for (_, j), c in norm.items() if j == i) for i in {j for _, j in norm}}
    return Identification(values, dict(zip(res.names, res.ci95)), delay, sigma, hold, res,
                          by_delay, noise, wbar, problem, lag, by_lag)


def _norm(res):
    """Return a fit's sum of squared normalised residuals per measured value."""
    return res.ssr / res.windows.meas.size


def _refit(rec, base, free, window_s, delay, sigma, old, progress, lag=0):
    problem = fit.Problem(rec, base, free, window_s, delay, sigma, lag=lag)
    return problem, fit.solve(problem, fit_x(old, problem), carry_states(old, problem),
                              progress=progress)


def fit_x(res, problem):
    """Return the scaled vector of a FitResult's values for another Problem (same names)."""
    return np.clip(res.values / problem.scales, problem.lower, problem.upper)


def _mean_rotor_speed(problem, values, first, end):
    Pp = problem._rows((np.array([values[n] for n in problem.free]) / problem.scales)[None])
    w = kernels.rotor_pass(Pp, problem.rec.esc, problem.n_sub, problem.h, problem.lags)[0]
    return float(np.mean(w[first:end]))
