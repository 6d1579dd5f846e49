"""
The tuner's exact speedups give the search it gave without them, bit for bit.

The flight order of the bound (batch_eval.BatchEvaluator._pruned), the split of small batches
over the threads (batch_eval.blocks) and the known costs of the refinement (tune.KnownCosts)
change what is flown, never a cost that can steer the search. The short study's record was
made at 28967d7, before any of them, and the sped-up code tuned it bit for bit (bec04cc); the
integration band's hold limit (7e928e0) changed the law, and with it the fuzzy candidates of
that study that held an axis outside the band for 8 s (the PID's result stayed bit for bit),
and the PID's band 0.10 rad (903d9b6) the PID's (and the fuzzy starts made from it);
test/data/tuned_at_903d9b6.json is the same study recorded by the sped-up code on that law
(tune.run(rec["variants"], **rec["study"]), the fields read below). The other tests here
check the speedups' exactness on today's law directly.
"""
import json
from pathlib import Path

import numpy as np

from quad_tuning import batch_eval, design, gwo, outputs, tune
from quad_tuning.suite import load_suite

DATA = Path(__file__).resolve().parent / 'data'


def _near_tuned(space, n, spread, seed):
    from quad_attitude_control.paths import config_dir
    x0 = space.clip(space.from_params(outputs.load_parameter_file(
        config_dir() / 'tuned' / f'{space.variant}.yaml')))
    rng = np.random.default_rng(seed)
    return space.clip(x0 * (1.0 + spread * (rng.random((n, space.dim)) - 0.5)))


class Unbounded:
    """The same evaluator without the bound: every candidate flies every episode."""

    def __init__(self, ev):
        self.ev = ev

    def __call__(self, X):
        return self.ev(X)


def test_bound_in_flight_order_keeps_every_cost_under_it_bit_for_bit():
    """GIVEN the suite, K = 2, bounds below and above PENALTY / K: J <= bound exact, else > it."""
    space = design.load_space('pid')
    ev = batch_eval.BatchEvaluator(space, load_suite('train'), seeds=[1, 2])
    X = _near_tuned(space, 16, 0.6, 1)
    exact = ev(X)
    rng = np.random.default_rng(2)
    for call in range(3):
        bound = np.sort(exact)[4 + 3 * call] * (1.0 + 0.02 * rng.standard_normal(X.shape[0]))
        bound[:3] = np.inf
        bound[3] = exact[3]                       # a tie: not above its bound, so exact
        bound[4] = batch_eval.PENALTY             # above PENALTY / K: the suite's order
        J = ev(X, bound)
        keep = exact <= bound
        assert np.array_equal(J[keep], exact[keep])
        assert np.all(J[~keep] > bound[~keep])
        assert np.any(~keep) and np.any(keep[5:])
    order = ev.flight_order()
    assert not np.array_equal(order, np.arange(len(ev.all_episodes))), (
        'the learnt order is the suite order: the reordered path was not exercised')


def test_gwo_with_the_bound_is_the_search_without_it():
    space = design.load_space('pid')
    suite = load_suite('train')
    ev = batch_eval.BatchEvaluator(space, suite, seeds=[1, 2])
    kw = dict(agents=8, iterations=4, runs=2, seed=5)
    fast = gwo.minimize(ev, space.lower, space.upper, bounded=True, **kw)
    plain = gwo.minimize(Unbounded(batch_eval.BatchEvaluator(space, suite, seeds=[1, 2])),
                         space.lower, space.upper, **kw)
    for name in ('best_x', 'best_cost', 'curves', 'leaders_x', 'leaders_cost'):
        assert np.array_equal(getattr(fast, name), getattr(plain, name)), name


def test_refinement_with_known_costs_is_the_search_that_flies_everything(monkeypatch):
    """From a nested point (20 coordinates on their bound): fewer flights, the same steps."""
    space = design.load_space('it2_nl_fopid')
    from quad_attitude_control.paths import config_dir
    it2 = outputs.load_parameter_file(config_dir() / 'tuned' / 'it2_fopid.yaml')
    x0, _ = tune.nested_start(space, it2)
    ev = batch_eval.BatchEvaluator(space, 'pulse', seeds=[1, 2])
    starts = np.vstack([x0, _near_tuned(space, 1, 0.1, 3)])
    j0 = ev(starts)
    stats = {}
    fast = tune.refine(ev, space, starts, j0, 2, stats=stats)

    class FliesEverything(tune.KnownCosts):
        def remember(self, x, j):
            pass

        def __call__(self, X, bound):
            self.known = {}
            return super().__call__(X, bound)

    monkeypatch.setattr(tune, 'KnownCosts', FliesEverything)
    plain = tune.refine(ev, space, starts, j0, 2)
    assert stats['reused'] >= 20, stats
    for a, b in zip(fast, plain):
        assert np.array_equal(a, b)


def test_a_small_batch_split_over_the_threads_costs_what_each_candidate_costs_alone():
    space = design.load_space('it2_fopid')
    ep = batch_eval.Episodes('pulse')
    packer = batch_eval.Packer(space, {'rate_hz': ep.scenario.rate_hz})
    P = packer.pack(_near_tuned(space, 20, 0.2, 4))
    assert batch_eval.blocks(20) == min(2, batch_eval.numba.get_num_threads()) or \
        batch_eval.blocks(20) == 1
    J, _ = ep.costs(packer.variant_id, P)
    alone = [ep.costs(packer.variant_id, P[i:i + 1])[0][0] for i in range(0, 20, 7)]
    assert np.array_equal(J[::7], alone)


def test_a_short_robust_study_tunes_what_the_code_before_the_speedups_tuned(tmp_path):
    """Every chosen vector, run best and refined cost equal the record, bit for bit."""
    rec = json.loads((DATA / 'tuned_at_903d9b6.json').read_text())
    tune.run(rec['variants'], out_dir=tmp_path, command='test', sink=lambda text: None,
             **rec['study'])
    for v, want in rec['results'].items():
        s = json.loads((tmp_path / f'{v}.summary.json').read_text())
        got = {'chosen_vector': [float(x).hex() for x in s['chosen']['vector']],
               'chosen_train_cost': float(s['chosen']['train_cost']).hex(),
               'run_best': [float(r['best_cost']).hex() for r in s['runs']],
               'refined': [float(c).hex() for c in s['refinement']['costs_after']],
               'refine_iterations_run': s['refinement']['iterations']}
        assert got == want, v
        assert set(s['stage_times_s']) >= {'gwo', 'refinement', 'acceptance', 'held-out seeds'}
