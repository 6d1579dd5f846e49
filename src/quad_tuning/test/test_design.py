"""Design vectors and bounds (Eq. (39), Table 3, DESIGN 7): load, map both ways, pack exactly."""
import numpy as np
import pytest
from quad_attitude_control import packing

from quad_tuning import design
from quad_tuning.batch_eval import Packer


@pytest.mark.parametrize('variant', design.VARIANTS)
def test_bounds_file_loads_and_maps_both_ways(variant):
    space = design.load_space(variant)
    assert space.variant == variant
    assert np.all(space.lower < space.upper)
    rng = np.random.default_rng(0)
    x = space.lower + rng.random(space.dim) * (space.upper - space.lower)
    params = space.to_params(x)
    assert params['variant'] == variant
    np.testing.assert_array_equal(space.from_params(params), x)
    # every gain of Eq. (39) (or its variant's analogue) is tuned on every axis
    for field in design.GAIN_FIELDS[variant]:
        for axis in design.AXES:
            assert f'{axis}.{field}' in space.labels


@pytest.mark.parametrize('variant', design.FUZZY_VARIANTS)
def test_mf_bounds_follow_table3(variant):
    space = design.load_space(variant)
    idx = space.index()
    for inp in design.INPUTS:
        for k, name in enumerate(design.SET_NAMES):
            label = f'mf.all.{inp}.c_{name}'
            if name in ('NL', 'PL'):
                assert label not in idx and space.pinned[label] == (-1.0 if name == 'NL' else 1.0)
            else:
                assert space.lower[idx[label]] == design.TABLE3_CENTERS_LOW[k]
                assert space.upper[idx[label]] == design.TABLE3_CENTERS_HIGH[k]
            sig = idx[f'mf.all.{inp}.sigma_{name}']
            assert (space.lower[sig], space.upper[sig]) == (0.1, 0.2)
    params = space.to_params(space.upper)
    for axis in design.AXES:
        assert params[f'{axis}.mf_v1_centers'][0] == -1.0
        assert params[f'{axis}.mf_v1_centers'][-1] == 1.0
        np.testing.assert_allclose(params[f'{axis}.mf_v2_sigma_lower'],
                                   0.5 * np.array(params[f'{axis}.mf_v2_sigma_upper']))


@pytest.mark.parametrize('variant', design.VARIANTS)
def test_packer_equals_the_controllers_pack_params(variant):
    space = design.load_space(variant)
    X = space.lower + np.random.default_rng(1).random((5, space.dim)) * (
        space.upper - space.lower)
    fast = Packer(space).pack(X)
    _, slow = packing.pack_params(variant, [
        {k: v for k, v in space.to_params(x).items() if k != 'variant'} for x in X])
    np.testing.assert_array_equal(fast, slow)


def test_bad_bounds_give_one_sentence_errors(tmp_path):
    with pytest.raises(ValueError, match='unknown variant'):
        design.space_from_dict({'variant': 'lqr', 'gains': {}})
    with pytest.raises(ValueError, match="bounds of 'pid_kd' are missing"):
        design.space_from_dict({'variant': 'pid', 'gains': {'pid_kp': [0, 1], 'pid_ki': [0, 1]}})
    with pytest.raises(ValueError, match='exceeds the upper'):
        design.space_from_dict({'variant': 'pid', 'gains': {
            'pid_kp': [2, 1], 'pid_ki': [0, 1], 'pid_kd': [0, 1]}})
    with pytest.raises(ValueError, match='not a tuned field'):
        design.space_from_dict({'variant': 'pid', 'gains': {
            'pid_kp': [0, 1], 'pid_ki': [0, 1], 'pid_kd': [0, 1], 'k1': [0, 1]}})
    with pytest.raises(ValueError, match='does not exist'):
        design.load_space('pid', tmp_path / 'missing.yaml')
    with pytest.raises(ValueError, match='entries'):
        design.load_space('pid').to_params([1.0])
