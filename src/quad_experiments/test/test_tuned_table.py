"""The tuning-study table renders every variant's figures from the study's own summaries."""
import json

from quad_attitude_control.paths import config_dir

from quad_experiments import tuned_table


def test_the_table_of_config_tuned_has_each_variant_and_its_summary_figures():
    data = tuned_table.collect()
    tuned = config_dir() / 'tuned'
    assert [r['variant'] for r in data['rows']] == list(tuned_table.ORDER)
    for row in data['rows']:
        s = json.loads((tuned / f"{row['variant']}.summary.json").read_text())
        assert row['heldout_mean'] == s['heldout']['mean']
        assert row['gwo_best'] == min(r['best_cost'] for r in s['runs'])
    text = tuned_table.markdown(data)
    rows = [line for line in text.splitlines() if line.startswith('| ')]
    assert len(rows) == len(tuned_table.ORDER) + 1              # the header and 5 rows
    assert f"{data['rows'][0]['heldout_mean']:.2f}" in text


def test_a_folder_without_a_study_is_one_line(tmp_path, capsys):
    assert tuned_table.main(['--dir', str(tmp_path)]) == 2
    assert 'not a study folder' in capsys.readouterr().err
