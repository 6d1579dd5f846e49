"""
Tracking metrics of Eqs. (40)-(42) and the tuning cost of Eq. (38), from sampled errors.

Errors e = r − y are given in rad, sampled every dt [s], shaped [K, 3] (one run) or [N, K, 3]
(a batch); metrics are returned per axis in degrees: MAE [deg], IAE [deg·s], RMSE [deg].
Integrals use the rectangle rule over the K samples (T = K·dt), as a 50 Hz loop sees them.
"""
import numpy as np

# Cost [deg·s] of a candidate that leaves the envelope (non-finite samples or pinned on a stop).
# Large next to any real run (the pulse scenario with the stand at rest costs 480 deg·s) and
# finite, so the optimiser can still rank and average it.
PENALTY_COST = 1.0e6

STOP_ANGLE_RAD = np.radians(35.0)
STOP_MARGIN_RAD = np.radians(0.5)
MAX_TIME_ON_STOP_S = 0.5


def mae(err_rad):
    """Return max |e| [deg] per axis (Eq. 40); [..., K, 3] -> [..., 3]."""
    return np.degrees(np.max(np.abs(err_rad), axis=-2))


def iae(err_rad, dt):
    """Return ∫|e| dt [deg·s] per axis (Eq. 41); [..., K, 3] -> [..., 3]."""
    return np.degrees(np.sum(np.abs(err_rad), axis=-2) * dt)


def rmse(err_rad, dt):
    """Return sqrt(∫e² dt / T) [deg] per axis (Eq. 42), T = K·dt; [..., K, 3] -> [..., 3]."""
    k = err_rad.shape[-2]
    return np.degrees(np.sqrt(np.sum(err_rad * err_rad, axis=-2) * dt / (k * dt)))


def axis_metrics(err_rad, dt):
    """Return {'mae_deg', 'iae_deg_s', 'rmse_deg'}: arrays [..., 3] (roll, pitch, yaw)."""
    err_rad = np.asarray(err_rad, dtype=np.float64)
    return {'mae_deg': mae(err_rad), 'iae_deg_s': iae(err_rad, dt),
            'rmse_deg': rmse(err_rad, dt)}


def in_envelope(att_rad, dt, stop_rad=STOP_ANGLE_RAD, margin_rad=STOP_MARGIN_RAD,
                max_on_stop_s=MAX_TIME_ON_STOP_S):
    """
    Return bool [...]: all samples finite and under max_on_stop_s [s] on a roll/pitch stop.

    att_rad [..., K, 3] measured attitude; "on a stop" is |roll| or |pitch| ≥ stop − margin.
    """
    att_rad = np.asarray(att_rad, dtype=np.float64)
    finite = np.all(np.isfinite(att_rad), axis=(-2, -1))
    rp = np.abs(np.nan_to_num(att_rad[..., :2], nan=0.0))
    on_stop = np.any(rp >= stop_rad - margin_rad, axis=-1)
    return finite & (np.sum(on_stop, axis=-1) * dt <= max_on_stop_s)


def cost(err_rad, dt, valid=None):
    """
    Return J = IAE_roll + IAE_pitch + IAE_yaw [deg·s] (Eq. 38); [..., K, 3] -> [...].

    Non-finite errors, a non-finite J, or valid == False (e.g. from `in_envelope`) give
    PENALTY_COST.
    """
    err_rad = np.asarray(err_rad, dtype=np.float64)
    with np.errstate(invalid='ignore', over='ignore'):
        j = np.sum(iae(err_rad, dt), axis=-1)
    bad = ~np.isfinite(j)
    if valid is not None:
        bad = bad | ~np.asarray(valid, dtype=bool)
    j = np.where(bad, PENALTY_COST, j)
    return float(j) if j.ndim == 0 else j
