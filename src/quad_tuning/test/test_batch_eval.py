"""The batch evaluator against the naive path (AttitudeLaw + Stand from Python), to 1e-9."""
import numpy as np
import pytest

from quad_plant_sim import sensor
from quad_tuning import batch_eval, design


def _candidates(space, n, seed):
    rng = np.random.default_rng(seed)
    mid = 0.5 * (space.lower + space.upper)
    # near the middle of the box, so most candidates fly the whole episode
    return mid + 0.3 * (rng.random((n, space.dim)) - 0.5) * (space.upper - space.lower)


@pytest.mark.parametrize('variant', design.VARIANTS)
def test_batch_matches_python_class_path(variant):
    space = design.load_space(variant)
    X = _candidates(space, 4, 2)
    ev = batch_eval.BatchEvaluator(space, 'pulse', noise=False)
    J = ev(X)
    ref = [batch_eval.reference_episode(variant, space.to_params(x), 'pulse', noise=False)['J']
           for x in X]
    np.testing.assert_allclose(J, ref, rtol=1e-9)
    assert np.all(np.isfinite(J)) and np.any(J < batch_eval.PENALTY)


def test_batch_matches_with_sensor_noise_on():
    space = design.load_space('adaptive_it2_nl_fopid')
    X = _candidates(space, 2, 3)
    J = batch_eval.BatchEvaluator(space, 'pulse', noise=True)(X)
    ref = [batch_eval.reference_episode(space.variant, space.to_params(x), 'pulse',
                                        noise=True)['J'] for x in X]
    np.testing.assert_allclose(J, ref, rtol=1e-9)


def test_bound_stops_only_candidates_above_it():
    space = design.load_space('it2_fopid')
    X = _candidates(space, 40, 4)
    ev = batch_eval.BatchEvaluator(space, 'pulse', noise=False, block=16)
    exact = ev(X)
    assert np.all(ev.last_status != batch_eval.ST_BOUNDED)
    bound = np.full(X.shape[0], np.median(exact[exact < batch_eval.PENALTY]))
    early = ev(X, bound)
    stopped = ev.last_status == batch_eval.ST_BOUNDED
    assert stopped.any()
    assert np.all(early[stopped] > bound[stopped])
    assert np.all(exact[stopped] >= early[stopped])
    np.testing.assert_array_equal(early[~stopped], exact[~stopped])


def test_unstable_candidate_gets_large_finite_cost():
    space = design.load_space('it2_fopid')
    bad = space.to_params(space.upper)     # largest gains and orders: driven onto the stops
    ep = batch_eval.Episodes('pulse', noise=False)
    J, status = ep.params_costs('it2_fopid', [bad])
    assert J[0] == batch_eval.PENALTY and np.isfinite(J[0])
    assert status[0] in (batch_eval.ST_PINNED, batch_eval.ST_NONFINITE)
    ref = batch_eval.reference_episode('it2_fopid', bad, 'pulse', noise=False)['J']
    assert ref == batch_eval.PENALTY


def test_shared_noise_table_equals_each_candidates_own_draws():
    # Episodes draws the sensor noise once for the batch (every candidate starts from the same
    # seed); the kernel's per-candidate generators must give the same costs bit for bit.
    space = design.load_space('it2_nl_fopid')
    ev = batch_eval.BatchEvaluator(space, 'pulse', noise=True)
    ep, st = ev.episodes, ev.episodes.stand
    assert np.any(ep.noise)
    X = _candidates(space, 6, 5)
    J, _ = ep.costs(ev.packer.variant_id, ev.packer.pack(X))
    n = X.shape[0]
    rep = lambda a: np.ascontiguousarray(np.repeat(a, n, axis=0))  # noqa: E731
    own, status = np.empty(n), np.zeros(n, dtype=np.int64)
    batch_eval.episode_costs(ev.packer.variant_id, ev.packer.pack(X), rep(st.Pp), rep(st.Dp),
                             rep(st.X), rep(st.S), np.repeat(st.rng, n),
                             np.empty((0, sensor.NOISE)), ep.R, st.substeps_per_step, st.h,
                             ep.ts, ep.stop_rad, ep.max_on_stop, np.full(n, np.inf), 10, 4,
                             ep.roundtrip, own, status)
    np.testing.assert_array_equal(J, own)
    assert np.sum(J < batch_eval.PENALTY) >= 3, J
