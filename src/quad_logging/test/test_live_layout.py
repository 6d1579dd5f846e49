"""
The stand's Foxglove layout (quad_logging.live_layout) in the app's import format.

GIVEN the layout model WHEN it is converted THEN every panel the split tree names has a config
and every config is placed once, n-way splits keep equal shares, the panels are the ones the
issue asks for, and every plot path names a topic the live view serves.
"""
import json

from quad_attitude_control import interface as itf
from quad_logging import live_feed, live_layout


def leaves(node):
    if isinstance(node, str):
        return [node]
    return leaves(node['first']) + leaves(node['second'])


def test_tree_and_configs_agree():
    doc = json.loads(live_layout.layout_text())
    ids = leaves(doc['layout'])
    assert sorted(ids) == sorted(doc['configById']) and len(set(ids)) == len(ids)
    assert {i.split('!')[0] for i in ids} == {'Plot', '3D', 'DiagnosticSummary'}
    top = doc['layout']                                   # three rows of equal height
    assert top['splitPercentage'] == 33.333 and top['second']['splitPercentage'] == 50.0
    titles = {c['foxglovePanelTitle'] for c in doc['configById'].values()}
    assert {'roll: attitude vs setpoint', 'pitch: attitude vs setpoint',
            'yaw: attitude vs setpoint', 'ESC pulses', 'adaptive gains', 'link health',
            'stand', 'diagnostics'} == titles


def test_every_plot_path_names_a_served_topic():
    doc = json.loads(live_layout.layout_text())
    served = {live_feed.ATTITUDE_DEG_TOPIC, live_feed.CONTROLLER_TOPIC, live_feed.LINK_TOPIC,
              itf.absolute(itf.ESC_TOPIC)}
    paths = [p for c in doc['configById'].values() for p in c.get('paths', [])]
    assert len(paths) == 3 * 2 + 4 + 6 + 5
    for p in paths:
        assert p['value'].split('.')[0] in served, p
        assert p['enabled'] and p['timestampMethod'] == 'receiveTime'
    attitude = [p['value'] for p in paths if p['value'].startswith(live_feed.ATTITUDE_DEG_TOPIC)]
    assert {v.split('.')[1] for v in attitude} == set(live_feed.ATTITUDE_FIELDS)
    assert doc['configById']['3D!stand']['followTf'] == itf.FRAME_ID
    assert doc['configById']['DiagnosticSummary!diagnostics']['topicToRender'] == \
        itf.absolute(itf.DIAGNOSTICS_TOPIC)
