"""
How stable an ordering is across re-tunes (issue 22 item 4, quad_experiments.retunes).

GIVEN two tuning output folders (here: the committed it2_fopid and pid sets, and the same with
it2_fopid's gains changed, as a re-tune with another GWO seed would) WHEN the reader flies both
on the same held-out seeds on every suite member THEN each group has each study's ordering, the
unchanged set has no spread, the changed one a spread equal to the difference of its means, and
each study ranks exactly one variant first; one study or an empty folder is refused.
"""
import json
import shutil

import numpy as np
import pytest
import yaml

from quad_attitude_control.paths import config_dir
from quad_experiments import retunes, suites


def _study(folder, kp_scale=1.0, seed=1):
    folder.mkdir()
    for v in ('it2_fopid', 'pid'):
        shutil.copyfile(config_dir() / 'tuned' / f'{v}.yaml', folder / f'{v}.yaml')
    path = folder / 'it2_fopid.yaml'
    doc = yaml.safe_load(path.read_text())
    p = doc['attitude_controller']['ros__parameters']
    p['roll.kp'] *= kp_scale
    path.write_text(yaml.safe_dump(doc))
    (folder / 'summary.json').write_text(json.dumps(
        {'seed': seed, 'protocol': 'robust', 'scenario': 'pulse',
         'variants': {'it2_fopid': {'heldout': {'mean': 24.0}}}}))
    return folder


@pytest.fixture(scope='module')
def doc(tmp_path_factory):
    root = tmp_path_factory.mktemp('retunes')
    a = _study(root / 'seed1')
    b = _study(root / 'seed2', kp_scale=0.7, seed=2)
    return retunes.run([a, b], n_seeds=3)


def test_each_group_has_every_studys_ordering_and_spread(doc):
    assert set(doc['groups']) == set(suites.GROUPS)
    for g, d in doc['groups'].items():
        assert len(d['orderings']) == 2
        v = d['variants']
        assert v['pid']['spread'] == 0.0
        per = v['it2_fopid']['per_study']
        assert v['it2_fopid']['spread'] == pytest.approx(abs(np.subtract(*per.values())))
        assert v['it2_fopid']['spread'] > 0.0
        assert sum(r['first'] for r in v.values()) == 2
    md = retunes.markdown(doc)
    assert 'spread [deg s]' in md and 'same ordering' in md


def test_one_study_or_an_empty_folder_is_refused(tmp_path):
    with pytest.raises(ValueError, match='two or more'):
        retunes.run([tmp_path])
    (tmp_path / 'a').mkdir()
    (tmp_path / 'b').mkdir()
    with pytest.raises(ValueError, match='holds no'):
        retunes.run([tmp_path / 'a', tmp_path / 'b'], n_seeds=2)


def test_the_tuners_own_figures_sit_under_their_variants_whatever_the_summarys_order():
    # A --merge'd summary.json lists pid last; the table's columns follow the header's names.
    doc = {'studies': {'a': {'seed': 1, 'protocol': 'robust', 'suite': 'train',
                             'heldout': {'pid': 1.0, 'it2_fopid': 2.0}},
                       'b': {'seed': 2, 'protocol': 'robust', 'suite': 'train',
                             'heldout': {'it2_fopid': 4.0, 'pid': 3.0}}},
           'groups': {}, 'settings': {'seeds': [1000]}}
    md = retunes.markdown(doc)
    table = md[md.index("The tuner's own"):].splitlines()
    head = next(line for line in table if line.startswith('| study'))
    rows = [line for line in table if line.startswith('| a ') or line.startswith('| b ')]
    cols = [c.strip() for c in head.strip('|').split('|')]
    for row in rows:
        cells = dict(zip(cols, (c.strip() for c in row.strip('|').split('|'))))
        want = doc['studies'][cells['study']]['heldout']
        assert {v: float(cells[v]) for v in want} == want
