"""
Grey Wolf Optimizer, Section 3.2, Eqs. (30)-(37); pure numpy, several runs in lockstep.

The pack of every run moves by Eqs. (34)-(36) towards its alpha, beta and delta wolves, the
three best positions that run has ever evaluated (a better candidate demotes the leaders below
it: alpha -> beta -> delta). The control parameter k follows Eq. (37),
k = 2 (1 - (t/T)^2), or the classic linear schedule k = 2 (1 - t/T) of the original GWO.

Runs are independent: run r draws every random number from its own generator, seeded by
``numpy.random.SeedSequence(seed, spawn_key=(r,))`` -- the r-th child of
``SeedSequence(seed).spawn(...)`` -- so any run is reproduced from (seed, run index) alone,
whether it ran alone or in a batch of 30. All runs advance in lockstep so that one call
``cost(X[R * N, d]) -> J[R * N]`` evaluates every wolf of every run at once (the batch
evaluator's fast path).

Evaluation budget: ``iterations`` evaluations of the pack per run, ``agents * iterations``
cost evaluations (the paper's protocol: 30 agents x 100 iterations = 3000 per run).
"""
from dataclasses import dataclass, field

import numpy as np

SCHEDULES = ('quadratic', 'linear')


def k_schedule(t, iterations, schedule='quadratic'):
    """Return k at iteration t of T = iterations: Eq. (37) (quadratic) or the linear schedule."""
    frac = t / iterations
    if schedule == 'quadratic':
        return 2.0 * (1.0 - frac * frac)
    if schedule == 'linear':
        return 2.0 * (1.0 - frac)
    raise ValueError(f'Unknown k schedule {schedule!r}; use one of {SCHEDULES}.')


def run_seed_sequence(seed, run_index):
    """Return the seed sequence of run `run_index` of a study seeded with `seed`."""
    return np.random.SeedSequence(int(seed), spawn_key=(int(run_index),))


@dataclass
class GwoResult:
    """Outcome of R runs: best positions [R, d], best costs [R] and best-so-far curves [R, T]."""

    best_x: np.ndarray
    best_cost: np.ndarray
    curves: np.ndarray
    seed: int
    run_indices: np.ndarray
    evaluations: int
    leaders_x: np.ndarray = field(repr=False, default=None)
    leaders_cost: np.ndarray = field(repr=False, default=None)


def _check_bounds(lower, upper):
    lower = np.asarray(lower, dtype=float).ravel()
    upper = np.asarray(upper, dtype=float).ravel()
    if lower.shape != upper.shape or lower.size == 0:
        raise ValueError('The lower and upper bounds must be non-empty vectors of equal length.')
    if not (np.all(np.isfinite(lower)) and np.all(np.isfinite(upper))):
        raise ValueError('The bounds must be finite numbers.')
    if np.any(lower > upper):
        bad = int(np.argmax(lower > upper))
        raise ValueError(f'Lower bound exceeds upper bound at dimension {bad}; swap them.')
    return lower, upper


class GreyWolfPacks:
    """
    R independent GWO runs advancing in lockstep (state: positions X[R, N, d], leaders).

    Use `positions()` to get the candidates to evaluate, `tell(J)` with their costs, then
    `move(t)` to advance the packs; `minimize()` wraps the loop.
    """

    def __init__(self, lower, upper, agents=30, iterations=100, runs=1, seed=0,
                 schedule='quadratic', run_indices=None, initial=None):
        """
        Create the packs and draw the initial positions uniformly inside the bounds.

        `initial` [m, d] (m < agents): positions that replace the first m wolves of every
        run after the draw (a warm start; the random streams stay those of the cold start).
        """
        self.lower, self.upper = _check_bounds(lower, upper)
        if int(agents) < 3:
            raise ValueError('GWO needs at least 3 agents (alpha, beta and delta).')
        if int(iterations) < 1 or int(runs) < 1:
            raise ValueError('iterations and runs must be at least 1.')
        k_schedule(0, 1, schedule)
        self.agents, self.iterations, self.schedule = int(agents), int(iterations), schedule
        if run_indices is None:
            run_indices = np.arange(int(runs))
        self.run_indices = np.asarray(run_indices, dtype=int)
        self.runs, self.seed = self.run_indices.size, int(seed)
        self.rngs = [np.random.default_rng(run_seed_sequence(seed, r)) for r in self.run_indices]
        d = self.lower.size
        span = self.upper - self.lower
        self.x = np.stack([self.lower + span * g.random((self.agents, d)) for g in self.rngs])
        if initial is not None:
            initial = np.atleast_2d(np.asarray(initial, dtype=float))
            if initial.shape[1] != d or initial.shape[0] >= self.agents:
                raise ValueError(f'initial must be [m < {self.agents}, {d}] positions, got '
                                 f'{list(initial.shape)}.')
            self.x[:, :initial.shape[0], :] = np.clip(initial, self.lower, self.upper)
        self.leaders_x = np.repeat(self.x[:, :1, :], 3, axis=1).copy()
        self.leaders_cost = np.full((self.runs, 3), np.inf)

    @property
    def dim(self):
        """Return the dimension d of the design vector."""
        return self.lower.size

    def positions(self):
        """Return every candidate of every run as one array X[R * N, d] (run-major)."""
        return self.x.reshape(-1, self.dim)

    def tell(self, costs):
        """Record the costs J[R * N] of `positions()`: keep the best three ever seen per run."""
        j = np.asarray(costs, dtype=float).reshape(self.runs, self.agents)
        j = np.where(np.isnan(j), np.inf, j)
        pool_cost = np.concatenate([self.leaders_cost, j], axis=1)
        # stable sort with the old leaders first: a newcomer must be strictly better to demote
        order = np.argsort(pool_cost, axis=1, kind='stable')[:, :3]
        pool_x = np.concatenate([self.leaders_x, self.x], axis=1)
        self.leaders_cost = np.take_along_axis(pool_cost, order, axis=1)
        self.leaders_x = np.take_along_axis(pool_x, order[:, :, None], axis=1)

    def move(self, t):
        """Move every wolf by Eqs. (31)-(36) with k(t) of the schedule; clip to the bounds."""
        k = k_schedule(t, self.iterations, self.schedule)
        shape = (2, 3, self.agents, self.dim)
        r = np.stack([g.random(shape) for g in self.rngs], axis=2)  # [2, 3, R, N, d]
        a = 2.0 * k * r[0] - k                          # Eq. (32)
        c = 2.0 * r[1]                                  # Eq. (33)
        lead = self.leaders_x.transpose(1, 0, 2)[:, :, None, :]  # [3, R, 1, d]
        dist = np.abs(c * lead - self.x[None])          # Eq. (36)
        xs = lead - a * dist                            # Eq. (35)
        self.x = xs.mean(axis=0)                        # Eq. (34)
        np.clip(self.x, self.lower, self.upper, out=self.x)


def minimize(cost, lower, upper, agents=30, iterations=100, runs=1, seed=0,
             schedule='quadratic', run_indices=None, callback=None, bounded=False,
             initial=None):
    """
    Minimise `cost(X[M, d]) -> J[M]` over the box [lower, upper] with R GWO runs in lockstep.

    Each of the `iterations` steps evaluates all R * agents wolves in one cost call, updates
    the leaders and moves the packs (Eqs. (30)-(37)). `callback(t, best_cost[R], evaluations)`
    is called after every evaluation. Returns a `GwoResult`.

    With `bounded`, the call is `cost(X, bound)` with bound[M] the delta wolf's cost of each
    candidate's run (+inf until three costs are known): a candidate that cannot become a
    leader may then be stopped early and reported with any cost above its bound. Only the
    best three costs ever seen steer the packs, so the search is the same either way.
    `initial` [m, d]: warm-start positions, the first m wolves of every run.
    """
    packs = GreyWolfPacks(lower, upper, agents, iterations, runs, seed, schedule, run_indices,
                          initial)
    curves = np.empty((packs.runs, packs.iterations))
    evaluations = 0
    for t in range(packs.iterations):
        x = packs.positions()
        if bounded:
            bound = np.repeat(packs.leaders_cost[:, 2], packs.agents)
            j = np.asarray(cost(x, bound), dtype=float).ravel()
        else:
            j = np.asarray(cost(x), dtype=float).ravel()
        if j.shape != (x.shape[0],):
            raise ValueError(f'The cost returned {j.shape} values for {x.shape[0]} candidates.')
        packs.tell(j)
        evaluations += x.shape[0]
        curves[:, t] = packs.leaders_cost[:, 0]
        if callback is not None:
            callback(t, packs.leaders_cost[:, 0].copy(), evaluations)
        if t + 1 < packs.iterations:
            packs.move(t)
    return GwoResult(
        best_x=packs.leaders_x[:, 0, :].copy(), best_cost=packs.leaders_cost[:, 0].copy(),
        curves=curves, seed=packs.seed, run_indices=packs.run_indices.copy(),
        evaluations=evaluations, leaders_x=packs.leaders_x.copy(),
        leaders_cost=packs.leaders_cost.copy())
