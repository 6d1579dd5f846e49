"""
What each mechanism of a tuned set adds: the same set with it switched off, on the same seeds.

For every tuned set the paper's claim ("the nonlinear gain dominates, the adaptation
complements", Section 5) is tested directly by flying, on the same held-out seeds,

- **adaptation off**: the set with gamma_p = gamma_d = 0 on every axis. The adaptive scaling
  then keeps K_p(t) = K_p, K_d(t) = K_d whatever its leakage or slope, so this is the set's
  nested non-adaptive point (quad_tuning.design.nested_params, CONTAINS) with every other
  parameter as tuned;
- **nonlinear gain off**: the linear FOPID of the same parameters: alpha_i = 0 and beta_i = 1
  with K_i1, K_i2 kept, which is kappa = K_i1 + K_i2 / 2 on a linear term, i.e. the nested
  linear point (K_i1 <- K_i1 + K_i2 / 2, K_i2 = 0, alpha_i = 0, beta_i = 1). Why K_i1 + K_i2 / 2
  and not K_i1: kappa(x) = K_i1 + K_i2 / (1 + exp(alpha_i x^2)) equals K_i1 + K_i2 / 2 at zero
  error, and with beta_i = 1 that is the law's slope at the set point, so the cut keeps the
  loop's small-signal gain (its bandwidth around the set point, where noise and regulation
  live) and removes only what the nonlinearity does away from it (kappa's fall with |x| and
  the power beta_i). Setting K_i2 = 0 alone would also lower the small-signal gain by K_i2 / 2
  and credit a gain change to the nonlinearity; that cut is flown too (`nl_off_k1`, the
  large-error gain K_i1) and shown beside it;
- **both off** (adaptive_it2_nl_fopid only): the it2_fopid point of the set.

J(set) - J(set with the mechanism off) per seed is what the mechanism adds (negative: it
lowers the cost), with a paired 95 % CI and the Wilcoxon signed-rank p. Pure: no ROS, no files.
"""
from quad_attitude_control.params import AXES
from quad_tuning.acceptance import adaptation_off

TERMS = (1, 2, 3)           # the P, I^lambda and D^mu nonlinear terms (Eq. 23)
CUTS = {
    'ad_off': 'adaptation off (gamma = 0)',
    'nl_off': 'nonlinear gain off (kappa = K_i1 + K_i2/2, alpha = 0, beta = 1)',
    'nl_off_k1': 'nonlinear gain off at its large-error gain (K_i2 = 0, alpha = 0, beta = 1)',
    'both_off': 'both off (the it2_fopid point)',
}


def has_adaptation(variant):
    """Return whether a variant adapts its gains (gamma_p, gamma_d)."""
    return variant.startswith('adaptive')


def has_nonlinear_gain(variant):
    """Return whether a variant has the nonlinear FOPID terms (K_i1, K_i2, alpha_i, beta_i)."""
    return 'nl' in variant.split('_')


def nonlinear_off(params, keep_small_signal=True):
    """
    Return a copy of a set whose nonlinear terms are linear: K_i2 = 0, alpha_i = 0, beta_i = 1.

    keep_small_signal: K_i1 <- K_i1 + K_i2 / 2 (the gain at zero error); else K_i1 is kept.
    """
    out = dict(params)
    for axis in AXES:
        for i in TERMS:
            k1 = float(params.get(f'{axis}.k{i}1', 0.0))
            k2 = float(params.get(f'{axis}.k{i}2', 0.0))
            out[f'{axis}.k{i}1'] = k1 + 0.5 * k2 if keep_small_signal else k1
            out[f'{axis}.k{i}2'] = 0.0
            out[f'{axis}.alpha{i}'] = 0.0
            out[f'{axis}.beta{i}'] = 1.0
    return out


def cuts(variant, params):
    """Return {cut: params} of the mechanism-off sets a variant has (empty for it2_fopid, pid)."""
    out = {}
    if has_adaptation(variant):
        out['ad_off'] = adaptation_off(params)
    if has_nonlinear_gain(variant):
        out['nl_off'] = nonlinear_off(params)
        out['nl_off_k1'] = nonlinear_off(params, keep_small_signal=False)
    if has_adaptation(variant) and has_nonlinear_gain(variant):
        out['both_off'] = nonlinear_off(adaptation_off(params))
    return out


def cut_key(variant, cut):
    """Return the study key of a variant's cut: '<variant>/<cut>'."""
    return f'{variant}/{cut}'
