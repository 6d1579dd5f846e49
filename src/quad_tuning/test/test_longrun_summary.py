"""The long run's closing lines: a person reads the growth, the gains and the verdict."""
from quad_tuning import longrun


def summary(growth, bound):
    axis = {'kp_start': 1.0, 'kp_end': 1.2, 'kd_start': 0.1, 'kd_end': 0.11,
            'kp_last_minute_drift': 0.001, 'kd_last_minute_drift': -0.0002,
            'bound_reached': {'kp': bound, 'kd': False}}
    return {'cycles': 20, 'cycle_iae_deg_s': [10.0] * 19 + [10.0 * (1 + growth)],
            'last_vs_first': growth, 'projection_bound_reached': bound,
            'axes': {a: axis for a in ('roll', 'pitch', 'yaw')},
            'accepted': growth <= 0.1 and not bound, 'max_growth': 0.1}


def test_accepted_run_reads_in_a_few_lines():
    text = longrun.human(summary(0.05, False), 'adaptive_it2_fopid', 'pulse_10min')
    lines = text.splitlines()
    assert lines[0] == 'longrun: adaptive_it2_fopid on pulse_10min, 20 cycles'
    assert 'first 10.00, last 10.50 deg s (+5.0 %; accepted up to +10 %)' in lines[1]
    assert lines[-1] == '  verdict: ACCEPTED' and len(lines) == 6
    assert '{' not in text                                      # no raw JSON


def test_refusal_names_each_reason():
    text = longrun.human(summary(0.3, True), 'adaptive_it2_fopid', 'pulse_10min')
    assert text.splitlines()[-1] == ('  verdict: NOT ACCEPTED (the cycle IAE grew past the limit; '
                                     'an adaptive gain reached its projection bound)')
    assert 'bound reached: kp' in text
