"""The wait for a first compilation: elapsed time and what each node compiles, every few s."""
import io

from quad_experiments import startup_watch


def test_states_from_the_node_logs(tmp_path):
    log = tmp_path / 'plant_sim.log'
    assert startup_watch.node_state(log) == 'starting'            # no log yet
    log.write_text('[INFO] [plant_sim]: compiling the stand model: numba plant_advance, '
                   'lockstep mode (cached after the first run)\n')
    assert startup_watch.node_state(log) == ('compiling the stand model: numba plant_advance, '
                                             'lockstep mode')
    log.write_text(log.read_text() + '[INFO] [plant_sim]: stand model compiled in 312 s\n')
    assert startup_watch.node_state(log) == 'compiled in 312 s'


def test_ticker_writes_elapsed_time_every_few_seconds(tmp_path):
    now = [100.0]
    out = io.StringIO()
    (tmp_path / 'c.log').write_text('compiling the control law: numba law_step_t\n')
    ticker = startup_watch.Ticker(out, {'attitude_controller': tmp_path / 'c.log'},
                                  every_s=5.0, clock=lambda: now[0], start=40.0)
    assert ticker.tick() == ('  waiting 1:00 - attitude_controller: compiling the control '
                             'law: numba law_step_t')
    now[0] += 2.0
    assert ticker.tick() is None                                    # not yet 5 s later
    now[0] += 3.0
    assert ticker.tick().startswith('  waiting 1:05 - ')
    assert out.getvalue().count('\n') == 2                          # not a tty: one line each
