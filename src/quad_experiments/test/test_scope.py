"""
The scope study: orderings per suite member, attribution, cuts (issue 22 item 4, DESIGN §6).

GIVEN the committed gains WHEN the scope study flies them on the suite members THEN every
member carries its own ordering and the paper's pairs, each adaptive or nonlinear set its
mechanism-off sets on the same seeds, every cut per axis the paper's figure beside it; the
mechanism-off sets are the nested points they claim to be (they fly bit for bit as the smaller
variant with the same parameters), and the nonlinear cut keeps the law's gain at zero error.
"""
import numpy as np
import pytest

from quad_attitude_control.nonlinear import kappa
from quad_experiments import attribution, scope, scope_report, seed_study, suites
from quad_experiments.gains import gains
from quad_tuning import batch_eval
from quad_tuning.design import nested_params

SEEDS = seed_study.held_out_seeds(3)


def test_nonlinear_cut_keeps_the_gain_at_zero_error_and_is_linear():
    params = {'roll.k11': 2.0, 'roll.k12': 1.0, 'roll.alpha1': 5.0, 'roll.beta1': 0.7}
    cut = attribution.nonlinear_off(params)
    full0 = kappa(0.0, 2.0, 1.0, 5.0)
    assert cut['roll.k11'] == pytest.approx(full0) == pytest.approx(2.5)
    assert (cut['roll.k12'], cut['roll.alpha1'], cut['roll.beta1']) == (0.0, 0.0, 1.0)
    for x in (0.01, 0.3, 2.0):
        assert kappa(x, cut['roll.k11'], 0.0, 0.0) == pytest.approx(2.5)
    assert attribution.nonlinear_off(params, keep_small_signal=False)['roll.k11'] == 2.0


def test_cuts_per_variant():
    assert set(attribution.cuts('it2_fopid', {})) == set()
    assert set(attribution.cuts('pid', {})) == set()
    assert set(attribution.cuts('adaptive_it2_fopid', {})) == {'ad_off'}
    assert set(attribution.cuts('it2_nl_fopid', {})) == {'nl_off', 'nl_off_k1'}
    assert set(attribution.cuts('adaptive_it2_nl_fopid', {})) == {
        'ad_off', 'nl_off', 'nl_off_k1', 'both_off'}


@pytest.fixture(scope='module')
def pulse():
    return seed_study.SeedStudy('pulse', None, SEEDS)


def test_adaptation_off_flies_as_the_nested_non_adaptive_point(pulse):
    params = gains('adaptive_it2_nl_fopid')[0]
    cut = pulse.run('adaptive_it2_nl_fopid', attribution.adaptation_off(params))
    row = {k: v for k, v in params.items() if k != 'variant'}
    nested = pulse.run('it2_nl_fopid', row)
    np.testing.assert_array_equal(cut['J'], nested['J'])


def test_nonlinear_off_flies_as_the_linear_fopid_with_kappa_at_zero(pulse):
    params = gains('it2_nl_fopid')[0]
    cut = attribution.nonlinear_off(params)
    linear = {k: v for k, v in params.items() if k != 'variant'}
    for axis in ('roll', 'pitch', 'yaw'):
        for i in (1, 2, 3):
            linear[f'{axis}.k{i}'] = cut[f'{axis}.k{i}1']
    back = nested_params('it2_nl_fopid', linear)     # the design's nested point of it
    assert all(back[k] == pytest.approx(cut[k]) for k in back if k[-2:-1].isdigit())
    np.testing.assert_array_equal(pulse.run('it2_nl_fopid', cut)['J'],
                                  pulse.run('it2_fopid', linear)['J'])


@pytest.fixture(scope='module')
def study():
    return scope.run(['it2_fopid', 'adaptive_it2_nl_fopid', 'pid'], n_seeds=3)


def test_every_member_has_its_own_ordering_attribution_and_cuts(study):
    base = seed_study.plant_file_params(None)
    members, _ = suites.load_members(base)
    assert [m['label'] for m in study['members']] == [m.label for m in members]
    assert {m['group'] for m in study['members']} == set(suites.GROUPS)
    for m in study['members']:
        assert set(m['ordering']['order']) == {'it2_fopid', 'adaptive_it2_nl_fopid', 'pid'}
        cuts = {r['cut'] for r in m['attribution']}
        assert cuts == {'ad_off', 'nl_off', 'nl_off_k1', 'both_off'}
        for r in m['attribution']:
            assert r['cost']['seeds'] == 3 and set(r['axes']) == {'roll', 'pitch', 'yaw'}
        cut = m['cuts']['adaptive_it2_nl_fopid']
        assert cut['roll']['paper_table5'] == pytest.approx(100 * (33.24 - 101.38) / 101.38)
        assert cut['roll']['paper_text'] == -67.16
        assert m['cuts']['pid']['roll']['paper_table5'] is None
    pulse_member = next(m for m in study['members'] if m['scenario'] == 'pulse')
    bound = pulse_member['cuts']['adaptive_it2_nl_fopid']['cost']['floor_bound']
    assert -100 < bound < 0                     # the shipped pulse floor bounds every cut


def test_the_report_states_each_verdict_with_its_scope(study):
    md = scope_report.markdown(study)
    for g in suites.GROUPS:
        assert scope_report.GROUP_TEXT[g].capitalize() in md
    assert 'Attribution' in md and 'floor' in md
    # the gust member pins every flight on its stop by design: named, not in the cost matrix
    assert study['suites']['validation']['not_compared'] == ['saturating_gust@nominal']
    assert 'Not compared here: saturating_gust@nominal' in md
    assert not any(m['label'] == 'saturating_gust@nominal' for m in study['members'])
    for f in scope_report.paper_findings(study):
        assert 'training suite' in f or 'members' in f
    assert not any(f.endswith('reproduced.') for f in study['findings'])


def test_a_members_stand_is_the_one_flown(study):
    # the same scenario on two plants of a suite (e.g. pulse@nominal and pulse@late2, two more
    # samples of loop delay) must not cost the same: the member's perturbation reaches the
    # kernels (a stale numba cache of episode_metrics once flew the nominal delay for both)
    by = {}
    for m in study['members']:
        by.setdefault(m['scenario'], []).append(m)
    pairs = [ms for ms in by.values() if len(ms) > 1]
    assert pairs
    for ms in pairs:
        costs = {m['plant']: m['summary']['variants']['it2_fopid']['cost']['measured']['mean']
                 for m in ms}
        # two members that both left the envelope cost the penalty alike (pulse@late2 and
        # pulse@heavy_late2 with the pulse-tuned gains): compare the flights that stayed in it
        flown = {p: c for p, c in costs.items() if c < batch_eval.PENALTY}
        assert len(flown) >= 2 and len(set(flown.values())) == len(flown), costs
