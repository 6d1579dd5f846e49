"""
Various param related sub-commands.

`ros2 param list|get|set|describe|dump`, through the standard rcl_interfaces parameter services
every node offers (`<node>/list_parameters`, `get_parameters`, `set_parameters`,
`describe_parameters`), so they work with any ROS 2 node.
"""
import sys

from rcl_interfaces.msg import Parameter
from rcl_interfaces.msg import ParameterType
from rcl_interfaces.srv import DescribeParameters
from rcl_interfaces.srv import GetParameters
from rcl_interfaces.srv import ListParameters
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import get_parameter_value
from rclpy.parameter import PARAMETER_SEPARATOR_STRING
from rclpy.parameter import parameter_value_to_python
from ros2cli_lite.graph import absolute_node_name
from ros2cli_lite.graph import add_spin_time_argument
from ros2cli_lite.graph import CliNode
from ros2cli_lite.graph import DEFAULT_WAIT_S
from ros2cli_lite.interfaces import CliError
import yaml

GET_LABELS = {
    ParameterType.PARAMETER_BOOL: 'Boolean value is:',
    ParameterType.PARAMETER_INTEGER: 'Integer value is:',
    ParameterType.PARAMETER_DOUBLE: 'Double value is:',
    ParameterType.PARAMETER_STRING: 'String value is:',
    ParameterType.PARAMETER_BYTE_ARRAY: 'Byte values are:',
    ParameterType.PARAMETER_BOOL_ARRAY: 'Boolean values are:',
    ParameterType.PARAMETER_INTEGER_ARRAY: 'Integer values are:',
    ParameterType.PARAMETER_DOUBLE_ARRAY: 'Double values are:',
    ParameterType.PARAMETER_STRING_ARRAY: 'String values are:',
}
TYPE_NAMES = {
    ParameterType.PARAMETER_BOOL: 'boolean', ParameterType.PARAMETER_INTEGER: 'integer',
    ParameterType.PARAMETER_DOUBLE: 'double', ParameterType.PARAMETER_STRING: 'string',
    ParameterType.PARAMETER_BYTE_ARRAY: 'byte array',
    ParameterType.PARAMETER_BOOL_ARRAY: 'boolean array',
    ParameterType.PARAMETER_INTEGER_ARRAY: 'integer array',
    ParameterType.PARAMETER_DOUBLE_ARRAY: 'double array',
    ParameterType.PARAMETER_STRING_ARRAY: 'string array',
    ParameterType.PARAMETER_NOT_SET: 'not set',
}
FIELDS = {
    ParameterType.PARAMETER_BOOL: 'bool_value', ParameterType.PARAMETER_INTEGER: 'integer_value',
    ParameterType.PARAMETER_DOUBLE: 'double_value',
    ParameterType.PARAMETER_STRING: 'string_value',
    ParameterType.PARAMETER_BYTE_ARRAY: 'byte_array_value',
    ParameterType.PARAMETER_BOOL_ARRAY: 'bool_array_value',
    ParameterType.PARAMETER_INTEGER_ARRAY: 'integer_array_value',
    ParameterType.PARAMETER_DOUBLE_ARRAY: 'double_array_value',
    ParameterType.PARAMETER_STRING_ARRAY: 'string_array_value',
}


def _verb(verbs, name, help_text, handler):
    parser = verbs.add_parser(name, help=help_text)
    add_spin_time_argument(parser)
    parser.add_argument(
        '--include-hidden-nodes', action='store_true', help='Consider hidden nodes as well')
    parser.add_argument(
        '--timeout', metavar='N', type=float, default=DEFAULT_WAIT_S,
        help='Wait for N seconds until node becomes available (default %(default)s sec)')
    parser.set_defaults(_main=handler)
    return parser


def add_arguments(parser):
    """Add the `list`, `get`, `set`, `describe` and `dump` verbs."""
    verbs = parser.add_subparsers(
        title='Commands', dest='_verb',
        metavar='Call `ros2 param <command> -h` for more detailed usage.')
    lst = _verb(verbs, 'list', 'Output a list of available parameters', list_main)
    lst.add_argument('node_name', nargs='?', help='Name of the ROS node')
    lst.add_argument(
        '--param-prefixes', nargs='+', default=[],
        help='Only list parameters with the provided prefixes')
    lst.add_argument(
        '--param-type', action='store_true', help='Print parameter types with parameter names')
    get = _verb(verbs, 'get', 'Get parameter', get_main)
    get.add_argument('node_name', help='Name of the ROS node')
    get.add_argument('parameter_name', help='Name of the parameter')
    get.add_argument('--hide-type', action='store_true', help='Hide the type information')
    put = _verb(verbs, 'set', 'Set parameter', set_main)
    put.add_argument('node_name', help='Name of the ROS node')
    put.add_argument('parameter_name', help='Name of the parameter')
    put.add_argument('value', help='Value of the parameter')
    describe = _verb(verbs, 'describe',
                     'Show descriptive information about declared parameters', describe_main)
    describe.add_argument('node_name', help='Name of the ROS node')
    describe.add_argument('parameter_names', nargs='+', help='Names of the parameters')
    dump = _verb(verbs, 'dump', 'Show all of the parameters of a node in a YAML file format',
                 dump_main)
    dump.add_argument('node_name', help='Name of the ROS node')


def call(cli, node_name, service, srv_type, request, timeout_s):
    """Call `<node_name>/<service>` once; raise CliError ('Node not found', ...) on failure."""
    client = cli.node.create_client(srv_type, f'{node_name}/{service}')
    if not cli.wait_until(client.service_is_ready, timeout_s):
        if cli.find_node(node_name, include_hidden=True) is None:
            raise CliError('Node not found')
        raise CliError('Wait for service timed out')
    future = client.call_async(request)
    cli.spin_until_future(future)
    if future.result() is None:
        raise CliError(
            f"Exception while calling service of node '{node_name}': {future.exception()}")
    return future.result()


def get_main(args):
    """Print one parameter as 'Integer value is: 5' (or its value alone with --hide-type)."""
    node_name = absolute_node_name(args.node_name)
    with CliNode() as cli:
        response = call(cli, node_name, 'get_parameters', GetParameters,
                        GetParameters.Request(names=[args.parameter_name]), args.timeout)
    if not response.values:
        return 'Parameter not set'
    pvalue = response.values[0]
    if pvalue.type == ParameterType.PARAMETER_NOT_SET:
        print('Parameter not set.')
        return 0
    if pvalue.type not in GET_LABELS:
        return f"Unknown parameter type '{pvalue.type}'"
    value = getattr(pvalue, FIELDS[pvalue.type])
    print(value if args.hide_type else f'{GET_LABELS[pvalue.type]} {value}')
    return 0


def set_main(args):
    """Set one parameter; on rejection print the node's reason on stderr and exit with 1."""
    node_name = absolute_node_name(args.node_name)
    parameter = Parameter(
        name=args.parameter_name, value=get_parameter_value(string_value=args.value))
    with CliNode() as cli:
        response = call(cli, node_name, 'set_parameters', SetParameters,
                        SetParameters.Request(parameters=[parameter]), args.timeout)
    result = response.results[0]
    reason = f': {result.reason}' if result.reason else ''
    if result.successful:
        print('Set parameter successful' + reason)
        return 0
    print('Setting parameter failed' + reason, file=sys.stderr)
    return 1


def descriptor_lines(descriptor):
    """Return ros2cli's `param describe` lines of one rcl_interfaces/ParameterDescriptor."""
    lines = [f'Parameter name: {descriptor.name}',
             f'  Type: {TYPE_NAMES.get(descriptor.type, str(descriptor.type))}']
    if descriptor.description:
        lines.append(f'  Description: {descriptor.description}')
    lines.append('  Constraints:')
    if descriptor.read_only:
        lines.append('    Read only: true')
    ranges = list(descriptor.floating_point_range) + list(descriptor.integer_range)
    if ranges:
        lines += [f'    Min value: {ranges[0].from_value}', f'    Max value: {ranges[0].to_value}']
        if ranges[0].step:
            lines.append(f'    Step: {ranges[0].step}')
    if descriptor.additional_constraints:
        lines.append(f'    Additional constraints: {descriptor.additional_constraints}')
    return lines


def describe_main(args):
    """Print the descriptor (type, description, range) of each named parameter, as ros2cli."""
    node_name = absolute_node_name(args.node_name)
    with CliNode() as cli:
        response = call(cli, node_name, 'describe_parameters', DescribeParameters,
                        DescribeParameters.Request(names=args.parameter_names), args.timeout)
    for descriptor in response.descriptors:
        print('\n'.join(descriptor_lines(descriptor)))
    return 0


def _list_one(cli, node_name, args):
    names = sorted(call(
        cli, node_name, 'list_parameters', ListParameters,
        ListParameters.Request(prefixes=args.param_prefixes), args.timeout).result.names)
    if not args.param_type:
        return [f'  {name}' for name in names]
    described = call(cli, node_name, 'describe_parameters', DescribeParameters,
                     DescribeParameters.Request(names=names), args.timeout).descriptors
    types = {d.name: TYPE_NAMES.get(d.type, str(d.type)) for d in described}
    return [f'  {name} (type: {types[name]})' for name in names]


def list_main(args):
    """Print the parameter names of one node, or of every node under a 'node:' header."""
    with CliNode() as cli:
        if args.node_name:
            for line in _list_one(cli, absolute_node_name(args.node_name), args):
                print(line)
            return 0
        cli.spin_for(args.spin_time)
        services = {n for n, _ in cli.service_names_and_types(include_hidden=True)}
        for node in sorted(cli.node_names(args.include_hidden_nodes), key=lambda n: n.full_name):
            if f'{node.full_name}/list_parameters' in services:
                lines = _list_one(cli, node.full_name, args)
                print(f'{node.full_name}:', *lines, sep='\n')
    return 0


def _insert(tree, name, value):
    head, sep, rest = name.partition(PARAMETER_SEPARATOR_STRING)
    if sep:
        _insert(tree.setdefault(head, {}), rest, value)
    else:
        tree[name] = value


def dump_main(args):
    """Print all parameters of a node as a parameter file: `node: ros__parameters: ...`."""
    node_name = absolute_node_name(args.node_name)
    with CliNode() as cli:
        names = sorted(call(cli, node_name, 'list_parameters', ListParameters,
                            ListParameters.Request(), args.timeout).result.names)
        values = call(cli, node_name, 'get_parameters', GetParameters,
                      GetParameters.Request(names=names), args.timeout).values
    params = {}
    for name, pvalue in zip(names, values):
        value = parameter_value_to_python(pvalue)
        _insert(params, name, list(value) if isinstance(value, (list, tuple)) else value)
    print(yaml.dump({node_name: {'ros__parameters': params}}, default_flow_style=False))
    return 0
