"""The player's start rule (start_gate): which readers it waits for, and the line it logs."""
from quad_scenarios import start_gate as g

TOPIC = '/attitude_setpoint'


def test_node_names_resolve_in_the_players_namespace():
    assert g.resolve('attitude_controller', '/') == '/attitude_controller'
    assert g.resolve('attitude_controller', '/stand2') == '/stand2/attitude_controller'
    assert g.resolve('/attitude_controller', '/stand2') == '/attitude_controller'
    assert g.qualified('attitude_controller', '/stand2') == '/stand2/attitude_controller'
    assert g.qualified('recorder', '/') == '/recorder'


def test_a_node_list_is_a_list_or_one_string_and_empty_means_none():
    assert g.node_list(['attitude_controller']) == ['attitude_controller']
    assert g.node_list('a, b c') == ['a', 'b', 'c']
    assert g.node_list('') == [] and g.node_list(['']) == [] and g.node_list([]) == []
    assert g.node_list(None) == []


def test_a_recorder_matched_alone_does_not_start_the_player():
    wanted = ['/attitude_controller']
    assert g.waiting_for(TOPIC, wanted, ['/recorder'], 1, 1) == \
        f'a reader of {TOPIC} from /attitude_controller'
    assert g.waiting_for(TOPIC, wanted, ['/recorder', '/attitude_controller'], 2, 1) == ''


def test_the_controller_seen_but_not_yet_matched_by_the_writer_waits():
    wanted = ['/attitude_controller']
    line = g.waiting_for(TOPIC, wanted, ['/recorder', '/attitude_controller'], 1, 1)
    assert line == f'2 matched readers of {TOPIC} (1 so far)'


def test_a_controller_in_another_namespace_does_not_count():
    assert g.waiting_for(TOPIC, ['/stand2/attitude_controller'], ['/attitude_controller'],
                         1, 1) == f'a reader of {TOPIC} from /stand2/attitude_controller'


def test_the_count_alone_is_the_old_rule():
    assert g.waiting_for(TOPIC, [], [], 0, 1) == f'1 matched reader of {TOPIC} (0 so far)'
    assert g.waiting_for(TOPIC, [], ['/a'], 1, 1) == ''
    assert g.waiting_for(TOPIC, [], ['/a', '/b'], 2, 2) == ''
    # wait_for_subscribers above the named nodes still counts
    assert g.waiting_for(TOPIC, ['/attitude_controller'], ['/attitude_controller'], 1, 2) == \
        f'2 matched readers of {TOPIC} (1 so far)'


def test_the_readers_line_names_the_readers():
    assert g.readers_line([], 0) == '0 matched'
    assert g.readers_line(['/b', '/a'], 2) == '2 matched (/a, /b)'
    assert g.readers_line(['_NODE_NAMESPACE_UNKNOWN_/_NODE_NAME_UNKNOWN_'], 1) == \
        '1 matched (a node not yet named)'
