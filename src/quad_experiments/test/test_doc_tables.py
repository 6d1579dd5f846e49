"""
Tables in docs/ that a command produces agree with it (issue 22 item 5, DESIGN §6).

GIVEN the generated blocks of docs/ and the JSON their command saved (docs/data/) WHEN the
saved data are rendered again THEN every block is what the command wrote, every input file
(config/tuned, the stand, the scenario, the floor) is unchanged since it ran, and every block
in docs/ belongs to a generator; a hand-edited number or a re-tune without rerunning fails.
"""
import json
import re
import shutil

import pytest

from quad_experiments import doc_tables


@pytest.mark.parametrize('name', list(doc_tables.GENERATORS))
def test_committed_block_agrees_with_its_command(name):
    assert doc_tables.check(name) == []


def test_every_generated_block_in_docs_has_its_generator():
    rendered = {}
    for name in doc_tables.GENERATORS:
        saved = json.loads(doc_tables.data_path(name).read_text())
        for doc, bodies in doc_tables.rendered(name, saved['data']).items():
            rendered.setdefault(doc, set()).update(bodies)
    for path in sorted(doc_tables.docs_dir().glob('*.md')):
        for block, (command, _) in doc_tables.blocks(path.read_text()).items():
            assert block in rendered.get(path.name, ()), (path.name, block, command)


def test_the_stale_figures_of_issue_22_are_gone():
    cal = (doc_tables.docs_dir() / 'noise_calibration.md').read_text()
    exp = (doc_tables.docs_dir() / 'experiments.md').read_text()
    assert 'were tuned on the former noise level' not in cal
    assert '**Chosen: f = 0.1.**' not in cal
    assert '1.26–2.02' not in exp


@pytest.fixture
def docs_copy(tmp_path, monkeypatch):
    shutil.copytree(doc_tables.docs_dir(), tmp_path / 'docs',
                    ignore=shutil.ignore_patterns('*.png', '*.svg'))
    monkeypatch.setattr(doc_tables, 'docs_dir', lambda: tmp_path / 'docs')
    return tmp_path / 'docs'


def test_a_hand_edited_table_fails(docs_copy):
    path = docs_copy / 'experiments.md'
    text = path.read_text()
    body = doc_tables.blocks(text)['floor'][1]
    edited = re.sub(r'(\| it2_fopid \| )(\d)', lambda m: m[1] + str((int(m[2]) + 1) % 10), body,
                    count=1)             # one digit of the it2_fopid row, whatever the figures
    assert edited != body
    path.write_text(doc_tables.replace(text, 'floor', edited))
    problems = doc_tables.check('floor')
    assert len(problems) == 1 and 'differs' in problems[0]


def test_an_input_changed_since_the_command_ran_fails(docs_copy):
    path = docs_copy / 'data' / 'noise_calibration.json'
    saved = json.loads(path.read_text())
    tuned = next(k for k in saved['inputs'] if k.startswith('config/tuned/'))
    saved['inputs'][tuned] = '0' * 64                 # as if config/tuned was re-tuned since
    path.write_text(json.dumps(saved))
    problems = doc_tables.check('noise_calibration')
    assert len(problems) == 1 and tuned in problems[0]


def test_a_missing_saved_record_fails(docs_copy):
    (docs_copy / 'data' / 'floor.json').unlink()
    assert 'missing' in doc_tables.check('floor')[0]


def test_replace_rewrites_only_its_block_and_refuses_a_missing_one():
    text = ('a\n<!-- generated: t by `cmd --update-docs` (do not edit) -->\nold\n'
            '<!-- end t -->\nb\n')
    new = doc_tables.replace(text, 't', '| x |')
    assert new == text.replace('old\n', '| x |\n')
    assert doc_tables.blocks(new) == {'t': ('cmd --update-docs', '| x |\n')}
    with pytest.raises(ValueError, match='0 blocks'):
        doc_tables.replace(text, 'other', 'x')
