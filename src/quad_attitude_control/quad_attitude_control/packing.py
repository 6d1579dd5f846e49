"""
Build the kernel's inputs: parameter dicts -> packed P [N, NP], memory M [N, NM].

    vid, P = pack_params(variant, params)      # params: dict or list of N dicts (partial ok)
    set_columns(P, names, values)              # write raw columns [N, len(names)], re-derive
    M = new_memory(P)                          # zeroed + reset_memory applied
    reset_memory(P, M)                         # (from variants) in place

Raw columns follow params.py; derived columns (sample time, MF q = 1/(2 sigma^2), low-pass
coefficients, fractional operator coefficients) are recomputed from them, vectorised over N,
by `derive(P)`, so the tuner can write a whole pack of candidates with `set_columns` cheaply.
"""
import math

import numpy as np

from . import params as prm
from . import variants as v
from .fractional import OP_SIZE, pack_operators
from .fuzzy import MF_SIZE
from .mixer import speed_sq_at_pulse


def _columns():
    cols = {}
    i = 0
    for spec in prm.SPECS.values():
        if '.' in spec.name or spec.kind == 'string':
            continue
        cols[spec.name] = i
        i += 1
    assert i == v.G_TS, 'global layout of variants.py disagrees with params.py'
    for ax, axis in enumerate(prm.AXES):
        i = 0
        for field in prm.AXIS_FIELDS:
            cols[f'{axis}.{field}'] = v.NG + ax * v.NA + i
            i += 7 if prm.SPECS[f'{axis}.{field}'].kind == 'double_array' else 1
        assert i == v.A_MF, 'axis layout of variants.py disagrees with params.py'
    return cols


COLUMNS = _columns()


def variant_id(name):
    """Return the kernel's id of a variant name (ValueError with the valid names)."""
    if name not in v.VARIANT_IDS:
        raise ValueError(f'Unknown variant {name!r}; choose one of {", ".join(prm.VARIANTS)}.')
    return v.VARIANT_IDS[name]


def pack_params(variant, params):
    """Return (variant id, P [N, NP]) for a dict or a list of dicts (missing names = defaults)."""
    rows = [params] if isinstance(params, dict) else list(params)
    P = np.zeros((len(rows), v.NP))
    for n, row in enumerate(rows):
        values = prm.complete(row)
        for name, col in COLUMNS.items():
            val = values[name]
            if prm.SPECS[name].kind == 'double_array':
                P[n, col:col + 7] = np.asarray(val, dtype=float)
            else:
                P[n, col] = float(val)
        P[n, v.G_LFUZZY] = 1.0 if values['lambda_mode'] == 'fuzzy' else 0.0
    derive(P)
    return variant_id(variant), P


def set_columns(P, names, values):
    """Write raw parameter values [N, len(names)] (arrays: 7 columns each) and re-derive."""
    values = np.asarray(values, dtype=float)
    j = 0
    for name in names:
        col = COLUMNS[name]
        width = 7 if prm.SPECS[name].kind == 'double_array' else 1
        P[:, col:col + width] = values[:, j:j + width]
        j += width
    derive(P)


def _pack_ops(P, col, order, n_int, ts):
    """Pack N operators into P[:, col:col + OP_SIZE]: the code of fractional.pack_operator."""
    pack_operators(P[:, col:col + OP_SIZE], order, n_int, ts)


def _lowpass(hz, ts):
    return np.where(hz > 0.0, 1.0 - np.exp(-2.0 * math.pi * np.maximum(hz, 0.0) * ts), 0.0)


def derive_supply(P):
    """Recompute the columns that follow the supply voltage G_VBAT (the speed limits), in place."""
    for col, us in ((v.G_SMIN, v.G_USMIN), (v.G_SMAX, v.G_USMAX)):
        P[:, col] = speed_sq_at_pulse(P[:, us], P[:, v.G_D], P[:, v.G_KTM], P[:, v.G_KEM],
                                      P[:, v.G_RM], P[:, v.G_VBAT], P[:, v.G_US0], P[:, v.G_US1])


def derive(P):
    """Recompute every derived column of P from its raw columns, in place."""
    ts = 1.0 / P[:, v.G_RATE]
    P[:, v.G_TS] = ts
    tau = P[:, v.G_TAU]
    safe_tau = np.where(tau > 0.0, tau, 1.0)
    P[:, v.G_BUMP] = np.where(tau > 0.0, np.exp(-ts / safe_tau), 0.0)
    P[:, v.G_BUMPT] = np.where(tau > 0.0, ts / safe_tau, 0.0)
    derive_supply(P)
    for ax in range(3):
        o = v.NG + ax * v.NA
        raw = P[:, o + v.A_MF_RAW:o + v.A_MF_RAW + MF_SIZE]
        mf = P[:, o + v.A_MF:o + v.A_MF + MF_SIZE]
        for k in range(6):
            blk = raw[:, 7 * k:7 * (k + 1)]
            mf[:, 7 * k:7 * (k + 1)] = blk if k % 3 == 0 else 0.5 / blk ** 2
        P[:, o + v.A_DCOEF] = _lowpass(P[:, o + v.A_DHZ], ts)
        P[:, o + v.A_PDCOEF] = _lowpass(P[:, o + v.A_PDHZ], ts)
        tau = P[:, o + v.A_LTAU]
        P[:, o + v.A_LCOEF] = np.where(tau > 0.0, -np.expm1(-ts / np.where(tau > 0.0, tau, 1.0)),
                                       1.0)
        mu = P[:, o + v.A_MU]
        nd = (mu > 1.0).astype(float)
        _pack_ops(P, o + v.A_OPD, mu - nd, nd, ts)
        lam = P[:, o + v.A_LAM]
        ni = np.where(lam <= 1.0, 1.0, 2.0)
        _pack_ops(P, o + v.A_OPI, ni - lam, ni, ts)


def new_memory(P):
    """Return a reset memory array M [N, NM] for the packed parameters P."""
    M = np.zeros((P.shape[0], v.NM))
    v.reset_memory(P, M)
    return M


def new_outputs(n):
    """Return zeroed (esc_us [N, 4], sig [N, NSIG]) output arrays."""
    return np.zeros((n, 4)), np.zeros((n, v.NSIG))
