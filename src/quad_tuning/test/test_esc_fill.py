"""The recorder's bag gets every /esc_command, rebuilt from /controller/state where it lost one."""
from quad_attitude_control import interface as itf
from quad_attitude_control.controller_node import _answer_templates
from quad_logging.bag import BagBuffer, exact_cdr, TYPESTORE
from quad_tuning.graph_session import GraphSession


def test_lost_commands_are_rebuilt_as_the_controller_sent_them():
    esc_wire, _ = _answer_templates()
    stamps = [1_000_000_000 + k * 20_000_000 for k in range(4)]
    commands = [(1500.0 + k, 1490.25, 1510.5 - k, 1400.125) for k in range(4)]
    signals = {s: {**{n: c for n, c in zip(itf.ESC_NAMES, cmd)}, 'roll.e': 0.1}
               for s, cmd in zip(stamps, commands)}
    rec = {'esc': {stamps[1]: commands[1]}, 'signals': signals}     # 3 of 4 lost
    bag = BagBuffer()
    topic = itf.absolute(itf.ESC_TOPIC)
    assert GraphSession._fill_esc(rec, bag, topic) == 3
    assert rec['esc'] == dict(zip(stamps, commands))
    assert sorted(r[2] for r in bag.records) == [stamps[0], stamps[2], stamps[3]]
    for name, msgtype, stamp, data in bag.records:
        k = stamps.index(stamp)
        sent = esc_wire.fill(stamp=divmod(stamp, 1_000_000_000), effort=commands[k])
        assert (name, msgtype) == (topic, itf.ESC_TYPE)
        # The controller's message, field by field (CDR padding bytes are not initialised).
        got = TYPESTORE.deserialize_cdr(data, msgtype)
        want = TYPESTORE.deserialize_cdr(exact_cdr(itf.ESC_TYPE, bytes(sent)), msgtype)
        for field in ('name', 'position', 'velocity', 'effort'):
            assert list(getattr(got, field)) == list(getattr(want, field)), field
        assert (got.header.stamp.sec, got.header.stamp.nanosec, got.header.frame_id) == (
            want.header.stamp.sec, want.header.stamp.nanosec, want.header.frame_id)
        assert tuple(got.effort) == commands[k]
    # A state without the commands (none to rebuild from) adds nothing.
    rec = {'esc': {}, 'signals': {stamps[0]: {'roll.e': 0.0}}}
    assert GraphSession._fill_esc(rec, BagBuffer(), topic) == 0 and rec['esc'] == {}
