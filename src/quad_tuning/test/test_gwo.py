"""
GWO (Eqs. (30)-(37)) on shifted benchmark functions; seeds, schedule and bounds.

GWO is biased toward the origin (it reaches 1e-30 on the origin-centred sphere), so every
function here has its optimum away from the origin. Tolerances (stated, measured with margin):
shifted sphere d=5: every run < 1e-3, best position within 0.01; shifted Rastrigin d=3: best of
10 runs < 1e-2 and within 0.01 of the optimum (the nearest local minimum costs about 1);
shifted Rosenbrock d=2: best of 10 runs < 1e-4, within 0.01 of the optimum.
"""
import numpy as np
import pytest

from quad_tuning import gwo

SHIFT = np.array([1.7, -2.3, 0.9, 3.1, -1.2])


def sphere(x):
    """Shifted sphere, minimum 0 at SHIFT."""
    return ((x - SHIFT[:x.shape[1]]) ** 2).sum(axis=1)


def rastrigin(x):
    """Shifted Rastrigin, minimum 0 at SHIFT."""
    z = x - SHIFT[:x.shape[1]]
    return 10.0 * z.shape[1] + (z * z - 10.0 * np.cos(2.0 * np.pi * z)).sum(axis=1)


def rosenbrock(x):
    """Shifted Rosenbrock, minimum 0 at SHIFT."""
    z = x - SHIFT[:x.shape[1]] + 1.0
    return (100.0 * (z[:, 1:] - z[:, :-1] ** 2) ** 2 + (1.0 - z[:, :-1]) ** 2).sum(axis=1)


def box(d, half=5.0):
    """Return symmetric bounds of dimension d."""
    return -half * np.ones(d), half * np.ones(d)


def test_shifted_sphere_every_run_converges():
    res = gwo.minimize(sphere, *box(5), agents=30, iterations=300, runs=10, seed=0)
    assert np.all(res.best_cost < 1e-3)
    best = res.best_x[np.argmin(res.best_cost)]
    np.testing.assert_allclose(best, SHIFT, atol=0.01)


def test_shifted_rastrigin_best_run_finds_global_basin():
    res = gwo.minimize(rastrigin, *box(3), agents=30, iterations=300, runs=10, seed=1)
    assert res.best_cost.min() < 1e-2
    np.testing.assert_allclose(res.best_x[np.argmin(res.best_cost)], SHIFT[:3], atol=0.01)


def test_shifted_rosenbrock_best_run_converges():
    res = gwo.minimize(rosenbrock, *box(2), agents=30, iterations=300, runs=10, seed=2)
    assert res.best_cost.min() < 1e-4
    np.testing.assert_allclose(res.best_x[np.argmin(res.best_cost)], SHIFT[:2], atol=0.01)


def test_run_is_reproducible_from_seed_and_run_index_alone():
    batch = gwo.minimize(rastrigin, *box(3), agents=12, iterations=40, runs=6, seed=7)
    alone = gwo.minimize(rastrigin, *box(3), agents=12, iterations=40, seed=7, run_indices=[4])
    np.testing.assert_array_equal(alone.best_x[0], batch.best_x[4])
    np.testing.assert_array_equal(alone.curves[0], batch.curves[4])
    again = gwo.minimize(rastrigin, *box(3), agents=12, iterations=40, runs=6, seed=7)
    np.testing.assert_array_equal(again.curves, batch.curves)
    other = gwo.minimize(rastrigin, *box(3), agents=12, iterations=40, runs=6, seed=8)
    assert not np.array_equal(other.curves, batch.curves)
    # runs of one study differ from each other (independent streams)
    assert len({tuple(row) for row in batch.best_x}) == 6


def test_k_schedule_is_eq37_and_linear_option():
    t = np.arange(101)
    k = np.array([gwo.k_schedule(i, 100) for i in t])
    np.testing.assert_allclose(k, 2.0 * (1.0 - (t / 100.0) ** 2))
    assert k[0] == 2.0 and k[-1] == 0.0 and np.all(np.diff(k) < 0)
    lin = np.array([gwo.k_schedule(i, 100, 'linear') for i in t])
    np.testing.assert_allclose(lin, 2.0 * (1.0 - t / 100.0))
    with pytest.raises(ValueError, match='schedule'):
        gwo.k_schedule(0, 10, 'cubic')


def test_move_uses_eq37_k(monkeypatch):
    seen = []
    real = gwo.k_schedule

    def spy(t, iterations, schedule='quadratic'):
        seen.append((t, iterations, schedule))
        return real(t, iterations, schedule)

    monkeypatch.setattr(gwo, 'k_schedule', spy)
    gwo.minimize(sphere, *box(2), agents=5, iterations=6, seed=0)
    assert [s[0] for s in seen if s[1] == 6] == [0, 1, 2, 3, 4]


def test_positions_stay_inside_bounds_when_optimum_is_outside():
    lower, upper = np.array([-1.0, -1.0, 0.5]), np.array([1.0, 0.0, 0.5])
    seen = []

    def cost(x):
        seen.append(x.copy())
        return sphere(x)

    res = gwo.minimize(cost, lower, upper, agents=10, iterations=50, runs=3, seed=3)
    allx = np.concatenate(seen)
    assert np.all(allx >= lower) and np.all(allx <= upper)
    assert np.all(allx[:, 2] == 0.5)  # pinned dimension stays pinned
    # optimum of the shifted sphere projected on the box: (1, -1, 0.5)
    np.testing.assert_allclose(res.best_x, [[1.0, -1.0, 0.5]] * 3, atol=1e-3)


def test_leaders_are_best_three_ever_seen():
    calls = []

    def cost(x):
        j = sphere(x)
        calls.append(j)
        return j

    res = gwo.minimize(cost, *box(4), agents=8, iterations=20, seed=4)
    allj = np.sort(np.concatenate(calls))
    np.testing.assert_array_equal(res.leaders_cost[0], allj[:3])
    assert np.all(np.diff(res.curves[0]) <= 0)
    assert res.evaluations == 8 * 20


def test_nan_costs_never_lead_and_bad_input_is_rejected():
    def cost(x):
        j = sphere(x)
        j[::2] = np.nan
        return j

    res = gwo.minimize(cost, *box(2), agents=6, iterations=10, seed=5)
    assert np.isfinite(res.best_cost).all()
    with pytest.raises(ValueError, match='Lower bound exceeds'):
        gwo.minimize(sphere, [1.0], [0.0])
    with pytest.raises(ValueError, match='at least 3 agents'):
        gwo.minimize(sphere, [0.0], [1.0], agents=2)
    with pytest.raises(ValueError, match='returned'):
        gwo.minimize(lambda x: np.zeros(1), [0.0, 0.0], [1.0, 1.0], agents=4, iterations=2)


def test_bounded_costs_give_the_same_search():
    calls = []

    def bounded(x, bound):
        j = rastrigin(x)
        calls.append(bound.copy())
        # a stopped candidate reports any value above its bound: here just above it
        return np.where(j > bound, np.minimum(j, bound + 1e-9), j)

    exact = gwo.minimize(rastrigin, *box(3), agents=10, iterations=30, runs=3, seed=9)
    early = gwo.minimize(bounded, *box(3), agents=10, iterations=30, runs=3, seed=9,
                         bounded=True)
    np.testing.assert_array_equal(early.best_x, exact.best_x)
    np.testing.assert_array_equal(early.curves, exact.curves)
    assert np.all(np.isinf(calls[0])) and np.all(np.isfinite(calls[-1]))


def test_warm_start_replaces_the_first_wolves_and_keeps_the_streams():
    from quad_tuning.gwo import GreyWolfPacks
    lo, hi = np.zeros(3), np.ones(3)
    cold = GreyWolfPacks(lo, hi, agents=5, runs=2, seed=3)
    warm = GreyWolfPacks(lo, hi, agents=5, runs=2, seed=3, initial=[[0.5, 0.25, 2.0]])
    assert (warm.x[:, 0] == [0.5, 0.25, 1.0]).all()          # clipped to the box
    assert (warm.x[:, 1:] == cold.x[:, 1:]).all()
    with pytest.raises(ValueError):
        GreyWolfPacks(lo, hi, agents=3, runs=1, initial=np.zeros((3, 3)))
