"""
Least squares of simulated vs recorded trajectories over short windows (multiple shooting).

The recording is cut into windows of `window_s`; each window starts from its own fitted state
(roll, pitch, yaw and their rates: 6 unknowns per window) and is flown by the plant kernel with
the recorded ESC commands, so an error in one window cannot make the next diverge. The global
unknowns are plant parameters (flat config/plant_sim.yaml names, scaled to ~1 and bounded).
The residual of a sample is (simulated - measured) / sigma for the three angles and the three
rates; the sensor's delay shifts the measured samples (delay_samples = d: the sample published
at t_k is the true state at t_(k-d)); the command lag (sub-steps per sample, kernels'
docstring) runs the previous command for the first part of each period, as on a stand flown in
real time.

Levenberg-Marquardt with the window states eliminated by the Schur complement (the Jacobian is
block-sparse: a window's state acts on that window only), finite differences for the Jacobian
(one batched kernel call per iteration: one row per parameter perturbation and window), steps
projected onto the bounds. The covariance of the parameters is s^2 (Schur complement)^-1 with
s^2 the residual variance per degree of freedom, the window states being nuisance parameters.
"""
from dataclasses import dataclass, field

import numpy as np

from quad_plant_sim import model as plant
from quad_plant_sim.params import PLANT_INDEX, BY_NAME

from . import kernels

INERTIAS = ('model.ixx', 'model.iyy', 'model.izz')
VISCOUS = tuple(f'stand.viscous_friction_{a}' for a in ('roll', 'pitch', 'yaw'))
COULOMB = tuple(f'stand.coulomb_friction_{a}' for a in ('roll', 'pitch', 'yaw'))
FREE = INERTIAS + ('model.motor_torque_constant',) + VISCOUS + COULOMB + ('stand.cg_height',)
MOTOR = ('model.motor_torque_constant', 'model.motor_back_emf_constant', 'model.motor_resistance',
         'model.rotor_inertia', 'model.drag_constant', 'battery.voltage', 'esc.min_us',
         'esc.max_us')
AXIS_OF = {n: i for i, a in enumerate(('roll', 'pitch', 'yaw'))
           for n in (f'stand.viscous_friction_{a}', f'stand.coulomb_friction_{a}')}
AXIS_OF.update({'model.ixx': 0, 'model.iyy': 1, 'model.izz': 2})


def scale_and_bounds(name, base):
    """Return (scale, low, high) of a fitted parameter [its unit] around its base value."""
    p = BY_NAME[name]
    if name == 'stand.cg_height':
        return 0.01, -0.05, 0.05
    if name.startswith('stand.') and 'friction' in name:
        scale = max(abs(base), 1e-4)
        return scale, 0.0, max(20.0 * scale, 0.05)
    scale = abs(base) if base else 1.0
    return scale, max(p.low, 0.2 * base), min(p.high, 5.0 * base)


@dataclass
class Windows:
    """M windows of W samples: meas [M, W, 6], esc [M, W + 1, 4] (the one before first too)."""

    starts: np.ndarray
    meas: np.ndarray
    esc: np.ndarray
    delay: int
    lags: np.ndarray = None      # [M, W] command lag of each sample [sub-steps]


def substeps_per_sample(rate_hz, base):
    """Return how many integration.substep_s steps of the resolved `base` make one sample."""
    return max(1, int(round(1.0 / (rate_hz * float(base['integration.substep_s'])))))


def sample_lags(lag, n):
    """Return the command lag of each of n samples [sub-steps] from one value or n values."""
    lags = np.broadcast_to(np.asarray(lag), (n,)).astype(np.int64)
    return np.ascontiguousarray(lags)


def cut_windows(rec, window, delay, skip, lag=0):
    """Return Windows of `window` samples inside the recording's gap-free segments."""
    starts = []
    for first, end in rec.segments:
        a = max(first, skip)
        while a + delay + window <= end:
            starts.append(a)
            a += window
    starts = np.array(starts, dtype=np.int64)
    if len(starts) == 0:
        raise ValueError('the recording is shorter than one identification window.')
    obs = np.concatenate([rec.att, rec.rates], axis=1)
    idx = starts[:, None] + np.arange(window)[None, :]
    cmd = np.concatenate([np.maximum(idx[:, :1] - 1, 0), idx], axis=1)
    return Windows(starts, obs[idx + delay], np.ascontiguousarray(rec.esc[cmd]), delay,
                   np.ascontiguousarray(sample_lags(lag, rec.n)[idx]))


@dataclass
class FitResult:
    """A converged fit: values [their units], ci95, covariance of the scaled unknowns."""

    names: list
    values: np.ndarray
    ci95: np.ndarray
    scales: np.ndarray
    cov: np.ndarray
    states: np.ndarray            # [M, 6] window initial states
    ssr: float                    # sum of squared normalised residuals
    dof: int
    iterations: int
    at_bound: list = field(default_factory=list)
    pred: np.ndarray = None       # [M, W, 6] simulated samples of the windows
    windows: Windows = None

    @property
    def s2(self):
        """Return the residual variance per degree of freedom (1 if the sigmas are right)."""
        return self.ssr / max(self.dof, 1)


class Problem:
    """The least-squares problem of one recording, delay, command lag and free parameter set."""

    def __init__(self, rec, base, free=FREE, window_s=1.0, delay=1, sigma=(3e-3, 2e-2),
                 skip_s=1.0, lag=0):
        """
        Cut the windows; base: resolved plant parameters, sigma: (att [rad], rate [rad/s]).

        lag: the command lag [sub-steps of integration.substep_s], one value or one per sample,
        each within [0, sub-steps per sample).
        """
        self.rec, self.base, self.free = rec, dict(base), list(free)
        self.h = float(base['integration.substep_s'])
        self.n_sub = substeps_per_sample(rec.rate_hz, base)
        self.lags = sample_lags(lag, rec.n)
        if self.lags.min() < 0 or self.lags.max() >= self.n_sub:
            raise ValueError(f'command lag {self.lags.max() * self.h * 1e3:g} ms: must be within '
                             f'[0, {self.n_sub * self.h * 1e3:g}) ms (one sample).')
        self.window = max(5, int(round(window_s * rec.rate_hz)))
        self.win = cut_windows(rec, self.window, int(delay), int(round(skip_s * rec.rate_hz)),
                               self.lags)
        self.Pp0 = plant.pack_plant({k: v for k, v in base.items() if k in PLANT_INDEX})
        self.cols = np.array([PLANT_INDEX[n] for n in self.free], dtype=np.int64)
        sb = np.array([scale_and_bounds(n, base[n]) for n in self.free]).reshape(-1, 3)
        self.scales, self.lower, self.upper = sb[:, 0], sb[:, 1] / sb[:, 0], sb[:, 2] / sb[:, 0]
        self.motor_cols = np.array([PLANT_INDEX[n] for n in MOTOR])
        self.weights = np.repeat(1.0 / np.asarray(sigma, dtype=float), 3)

    @property
    def M(self):
        """Return the number of windows."""
        return len(self.win.starts)

    def x0(self):
        """Return the scaled base values of the free parameters, clipped to the bounds."""
        x = np.array([self.base[n] for n in self.free]) / self.scales
        return np.clip(x, self.lower, self.upper)

    def states0(self):
        """Return the windows' initial states from their first measured samples."""
        return self.win.meas[:, 0, :].copy()

    def _rows(self, X):
        """Return Pp rows [G, NPP] for scaled parameter vectors X [G, P]."""
        Pp = np.repeat(self.Pp0, X.shape[0], axis=0)
        Pp[:, self.cols] = X * self.scales
        return Pp

    def _rotors(self, Pp):
        """Return rotor speeds at the window starts [G, M, 4], one motor pass per motor model."""
        keys = [tuple(row[self.motor_cols]) for row in Pp]
        unique = {k: i for i, k in reversed(list(enumerate(keys)))}
        firsts = sorted(set(unique.values()))
        runs = kernels.rotor_pass(np.ascontiguousarray(Pp[firsts]), self.rec.esc, self.n_sub,
                                  self.h, self.lags)[:, self.win.starts]
        where = {i: j for j, i in enumerate(firsts)}
        return runs[[where[unique[k]] for k in keys]]

    def simulate(self, X, S):
        """Return simulated samples [G, M, W, 6] for parameters X [G, P], states S [G, M, 6]."""
        G, M = X.shape[0], self.M
        Pp = self._rows(X)
        X0 = np.zeros((G, M, plant.NX))
        X0[..., [plant.X_ROLL, plant.X_PITCH, plant.X_YAW, plant.X_ROLL_RATE, plant.X_PITCH_RATE,
                 plant.X_YAW_RATE]] = S
        X0[..., plant.X_W1:plant.X_W1 + 4] = self._rotors(Pp)
        esc = np.ascontiguousarray(np.broadcast_to(self.win.esc, (G,) + self.win.esc.shape)
                                   .reshape(G * M, self.window + 1, 4))
        lags = np.ascontiguousarray(np.broadcast_to(self.win.lags, (G,) + self.win.lags.shape)
                                    .reshape(G * M, self.window))
        out = kernels.simulate_windows(np.ascontiguousarray(np.repeat(Pp, M, axis=0)),
                                       X0.reshape(G * M, plant.NX), esc, self.n_sub, self.h,
                                       lags)
        return out.reshape(G, M, self.window, kernels.OUT)

    def residuals(self, pred):
        """Return normalised residuals [G, M, W*6] of simulated samples pred [G, M, W, 6]."""
        d = pred - self.win.meas[None]
        d[..., 2] = np.angle(np.exp(1j * d[..., 2]))        # yaw wraps
        d *= self.weights
        d = np.where(np.isfinite(d), d, 1e3)                 # a diverged window costs, not NaN
        return d.reshape(pred.shape[0], pred.shape[1], -1)

    def cost(self, x, S):
        """Return the sum of squared normalised residuals at (x, S)."""
        return float(np.sum(self.residuals(self.simulate(x[None], S[None]))[0] ** 2))

    def jacobian(self, x, S, eps_x=1e-6, eps_s=1e-6):
        """Return (r [M, n], A [M, n, P], B [M, n, 6]) by forward differences, one call."""
        P = len(x)
        X = np.repeat(x[None], 1 + P + 6, axis=0)
        X[1:1 + P] += eps_x * np.eye(P)
        SS = np.repeat(S[None], 1 + P + 6, axis=0)
        for c in range(6):
            SS[1 + P + c, :, c] += eps_s
        R = self.residuals(self.simulate(X, SS))
        A = np.moveaxis((R[1:1 + P] - R[0]) / eps_x, 0, -1)
        B = np.moveaxis((R[1 + P:] - R[0]) / eps_s, 0, -1)
        return R[0], A, B


def _schur(r, A, B, lam):
    """Return (S, g, AtB, Cinv, Btr) of the damped normal equations, window states eliminated."""
    AtA = np.einsum('mnp,mnq->pq', A, A)
    AtB = np.einsum('mnp,mnk->mpk', A, B)
    BtB = np.einsum('mnk,mnl->mkl', B, B)
    Atr = np.einsum('mnp,mn->p', A, r)
    Btr = np.einsum('mnk,mn->mk', B, r)
    diag_b = np.einsum('mkk->mk', BtB)
    C = BtB + (lam * diag_b + 1e-12)[..., None] * np.eye(6)
    Cinv = np.linalg.inv(C)
    S = AtA - np.einsum('mpk,mkl,mql->pq', AtB, Cinv, AtB)
    S += lam * np.diag(np.diag(AtA)) + 1e-12 * np.eye(len(Atr))
    g = Atr - np.einsum('mpk,mkl,ml->p', AtB, Cinv, Btr)
    return S, g, AtB, Cinv, Btr


def solve(problem, x=None, S=None, max_iter=60, tol=1e-6, progress=None):
    """Fit `problem` from (x, S) (default: base values, first samples); return FitResult."""
    x = problem.x0() if x is None else np.array(x, dtype=float)
    S = problem.states0() if S is None else np.array(S, dtype=float)
    r, A, B = problem.jacobian(x, S)
    cost = float(np.sum(r ** 2))
    lam = 1e-3
    it = 0
    for it in range(1, max_iter + 1):
        Sch, g, AtB, Cinv, Btr = _schur(r, A, B, lam)
        dx = -np.linalg.solve(Sch, g)
        x_new = np.clip(x + dx, problem.lower, problem.upper)
        dx = x_new - x
        dS = -np.einsum('mkl,ml->mk', Cinv, Btr + np.einsum('mpk,p->mk', AtB, dx))
        new = problem.cost(x_new, S + dS)
        if progress:
            progress(it, min(cost, new), lam)
        if new < cost:
            done = (cost - new) < tol * cost
            x, S, cost = x_new, S + dS, new
            lam = max(lam / 3.0, 1e-9)
            r, A, B = problem.jacobian(x, S)
            if done:
                break
        else:
            lam *= 4.0
            if lam > 1e8:
                break
    return _result(problem, x, S, r, A, B, cost, it)


def _result(problem, x, S, r, A, B, cost, iterations):
    Sch = _schur(r, A, B, 0.0)[0]
    n = r.size
    dof = n - len(x) - 6 * problem.M
    cov = (cost / max(dof, 1)) * np.linalg.pinv(Sch)
    values = x * problem.scales
    ci = 1.96 * np.sqrt(np.maximum(np.diag(cov), 0.0)) * problem.scales
    tight = 1e-6 * (problem.upper - problem.lower)
    at_bound = [n for n, xi, lo, hi, tol in zip(problem.free, x, problem.lower, problem.upper,
                                                tight)
                if (xi - lo < tol and lo > 0) or hi - xi < tol]
    pred = problem.simulate(x[None], S[None])[0]
    return FitResult(list(problem.free), values, ci, problem.scales, cov, S, cost, dof,
                     iterations, at_bound, pred, problem.win)
