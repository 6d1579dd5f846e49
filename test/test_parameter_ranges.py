"""Every declared parameter of the three nodes refuses NaN, +-inf, negative, huge, wrong types.

Issue 15 item 3. Each node runs as its own process; the probe lists its parameters
(list_parameters), reads their types and ranges (describe_parameters) and values, then asks to
set each one to every bad value in turn through the standard set_parameters service (what
`ros2 param set` calls). Every request must be refused with the parameter's name in the reason,
and afterwards every value must be what it was. A name the node does not have must be named in
the refusal too (rclpy's own message says "undeclared parameter(s): []").
"""
import math

from conftest import spin_until
import pytest

INT64_MAX = 2 ** 63 - 1
NODES = {
    'plant_sim lockstep': ('quad_plant_sim', 'plant_sim', '/plant_sim',
                           ['-p', 'mode:=lockstep']),
    'plant_sim realtime': ('quad_plant_sim', 'plant_sim', '/plant_sim', []),
    'serial_bridge': ('quad_serial_bridge', 'serial_bridge', '/serial_bridge',
                      ['-p', 'port:=/nonexistent/quad_stand']),
    'attitude_controller': ('quad_attitude_control', 'controller', '/attitude_controller', []),
}


def _value(kind, v):
    from rcl_interfaces.msg import ParameterType, ParameterValue
    pv = ParameterValue(type=kind)
    field = {ParameterType.PARAMETER_DOUBLE: 'double_value',
             ParameterType.PARAMETER_INTEGER: 'integer_value',
             ParameterType.PARAMETER_STRING: 'string_value',
             ParameterType.PARAMETER_BOOL: 'bool_value',
             ParameterType.PARAMETER_DOUBLE_ARRAY: 'double_array_value'}[kind]
    setattr(pv, field, v)
    return pv


def bad_values(descriptor):
    """Return [(label, ParameterValue)] that a parameter with `descriptor` must refuse."""
    from rcl_interfaces.msg import ParameterType as T
    kind = descriptor.type
    D, I, S, B, DA = (T.PARAMETER_DOUBLE, T.PARAMETER_INTEGER, T.PARAMETER_STRING,
                      T.PARAMETER_BOOL, T.PARAMETER_DOUBLE_ARRAY)
    wrong = [('string', _value(S, 'not a number')), ('bool', _value(B, True))]
    if kind == D:
        out = [('nan', _value(D, math.nan)), ('+inf', _value(D, math.inf)),
               ('-inf', _value(D, -math.inf)), ('huge', _value(D, 1e300)),
               ('huge negative', _value(D, -1e300))]
        low = descriptor.floating_point_range[0].from_value \
            if descriptor.floating_point_range else 0.0
        if low > -1.0:
            out.append(('negative', _value(D, -1.0)))
        return out + wrong + [('integer', _value(I, 1))]
    if kind == I:
        out = [('huge', _value(I, INT64_MAX)), ('huge negative', _value(I, -INT64_MAX))]
        low = descriptor.integer_range[0].from_value if descriptor.integer_range else 0
        if low > -1:
            out.append(('negative', _value(I, -1)))
        return out + wrong + [('nan', _value(D, math.nan)), ('+inf', _value(D, math.inf))]
    if kind == DA:
        return [(label, _value(DA, [v] * 7)) for label, v in (
            ('nan', math.nan), ('+inf', math.inf), ('-inf', -math.inf), ('huge', 1e300),
            ('huge negative', -1e300))] + wrong + [('nan scalar', _value(D, math.nan))]
    # STRING and BOOL: every number and the other type are the wrong type.
    return [('nan', _value(D, math.nan)), ('+inf', _value(D, math.inf)),
            ('-inf', _value(D, -math.inf)), ('negative', _value(I, -1)),
            ('huge', _value(I, INT64_MAX)),
            ('wrong type', _value(B, True) if kind == S else _value(S, 'yes'))]


class Probe:
    """The node's standard parameter services."""

    def __init__(self, node, target):
        from rcl_interfaces.srv import (DescribeParameters, GetParameters, ListParameters,
                                        SetParameters)
        self.node = node
        self.srv = {name: node.create_client(t, f'{target}/{name}') for name, t in (
            ('list_parameters', ListParameters), ('describe_parameters', DescribeParameters),
            ('get_parameters', GetParameters), ('set_parameters', SetParameters))}
        self.types = {'list_parameters': ListParameters,
                      'describe_parameters': DescribeParameters,
                      'get_parameters': GetParameters, 'set_parameters': SetParameters}

    def call(self, name, **fields):
        cli = self.srv[name]
        assert cli.wait_for_service(timeout_sec=60.0), f'{name} not offered in 60 s'
        future = cli.call_async(self.types[name].Request(**fields))
        assert spin_until(self.node, future.done, timeout=90.0), f'{name} did not answer in 90 s'
        return future.result()

    def values(self, names):
        return [_comparable(v) for v in self.call('get_parameters', names=names).values]


def _comparable(pv):
    from rclpy.parameter import parameter_value_to_python
    v = parameter_value_to_python(pv)
    return list(v) if isinstance(v, (list, tuple)) or hasattr(v, 'tolist') else v


@pytest.mark.parametrize('which', list(NODES))
def test_every_parameter_refuses_bad_values_with_its_name(which, start_node, rclpy_node):
    from rcl_interfaces.msg import Parameter
    package, exe, target, args = NODES[which]
    node = start_node(package, exe, '--ros-args', *args)
    probe = Probe(rclpy_node, target)
    names = list(probe.call('list_parameters').result.names)
    assert len(names) > 3, (names, node.log())
    descriptors = probe.call('describe_parameters', names=names).descriptors
    before = probe.values(names)
    requests = [(d.name, label, value) for d in descriptors for label, value in bad_values(d)]
    results = probe.call('set_parameters', parameters=[
        Parameter(name=name, value=value) for name, _, value in requests]).results
    assert len(results) == len(requests)
    accepted = [(name, label) for (name, label, _), r in zip(requests, results) if r.successful]
    unnamed = [(name, label, r.reason) for (name, label, _), r in zip(requests, results)
               if not r.successful and name not in r.reason]
    assert not accepted, f'{which} accepted {len(accepted)} bad values: {accepted[:20]}'
    assert not unnamed, f'{which} refused without naming the parameter: {unnamed[:10]}'
    after = probe.values(names)
    changed = [n for n, a, b in zip(names, before, after) if a != b and not (a != a and b != b)]
    assert not changed, changed
    print(f'{which}: {len(names)} parameters, {len(requests)} bad values refused')
    # A name the node does not have is named in the refusal.
    result = probe.call('set_parameters', parameters=[
        Parameter(name='no_such_parameter', value=_value(3, 1.0))]).results[0]
    assert not result.successful and 'no_such_parameter' in result.reason, result.reason
    assert node.alive()


@pytest.mark.parametrize('which,assignment,name', [
    ('plant_sim lockstep', 'lockstep_retry_s:=.nan', 'lockstep_retry_s'),
    ('plant_sim lockstep', 'lockstep_pause_at_ns:=4611686018427387904', 'lockstep_pause_at_ns'),
    ('serial_bridge', 'esc_max_us:=1e300', 'esc_max_us'),
    ('serial_bridge', 'esc_stop_us:=1100.0', 'esc_stop_us'),
    ('attitude_controller', 'roll.kp:=-1.0', 'roll.kp'),
])
def test_a_bad_value_at_start_is_one_sentence_naming_it(which, assignment, name, start_node):
    import time
    package, exe, _, args = NODES[which]
    node = start_node(package, exe, '--ros-args', *args, '-p', assignment)
    deadline = time.monotonic() + 30.0
    while node.alive() and time.monotonic() < deadline:
        time.sleep(0.1)
    log = node.log()
    assert not node.alive(), f'{which} runs with {assignment}'
    assert node.proc.returncode == 2 and name in log and 'Traceback' not in log, log
