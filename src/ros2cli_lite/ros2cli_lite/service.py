"""
Various service related sub-commands.

`ros2 service list [-t]` and `ros2 service call <service> <type> [values]`, as ros2cli prints
them.
"""
import time

from ros2cli_lite.graph import add_spin_time_argument
from ros2cli_lite.graph import CliNode
from ros2cli_lite.graph import open_graph
import yaml


def add_arguments(parser):
    """Add the `list` and `call` verbs."""
    verbs = parser.add_subparsers(
        title='Commands', dest='_verb',
        metavar='Call `ros2 service <command> -h` for more detailed usage.')
    lst = verbs.add_parser('list', help='Output a list of available services')
    add_spin_time_argument(lst)
    lst.add_argument(
        '-t', '--show-types', action='store_true', help='Additionally show the service type')
    lst.add_argument(
        '-c', '--count-services', action='store_true',
        help='Only display the number of services discovered')
    lst.add_argument(
        '--include-hidden-services', action='store_true', help='Consider hidden services as well')
    lst.set_defaults(_main=list_main)
    call = verbs.add_parser('call', help='Call a service')
    call.add_argument(
        'service_name', help="Name of the ROS service to call to (e.g. '/add_two_ints')")
    call.add_argument('service_type', help="Type of the ROS service (e.g. 'std_srvs/srv/Empty')")
    call.add_argument(
        'values', nargs='?', default='{}',
        help="Values to fill the service request with in YAML format (e.g. '{a: 1, b: 2}'), "
             'otherwise the service request will be published with default values')
    call.add_argument(
        '-r', '--rate', metavar='N', type=float, help='Repeat the call at a specific rate in Hz')
    call.set_defaults(_main=call_main)


def list_main(args):
    """Print every service name (and its types with -t), sorted, one per line."""
    with open_graph(args) as cli:
        cli.discover(args.spin_time)
        services = cli.service_names_and_types(args.include_hidden_services)
    if args.count_services:
        print(len(services))
        return 0
    for name, types in services:
        print(f'{name} [{", ".join(types)}]' if args.show_types else name)
    return 0


def call_main(args):
    """Call the service once (or at --rate Hz until Ctrl-C) and print request and response."""
    if args.rate is not None and args.rate <= 0:
        return 'rate must be greater than zero'
    # Imported here: numpy and the interfaces would cost `service list` 0.5 s.
    from ros2cli_lite.interfaces import get_service
    from ros2cli_lite.interfaces import set_message_fields
    srv = get_service(args.service_type)
    values = yaml.safe_load(args.values)
    request = srv.Request()
    try:
        set_message_fields(request, {} if values is None else values)
    except Exception as e:
        return f'Failed to populate field: {e}'
    package, name = args.service_type.split('/')[0], args.service_type.split('/')[-1]
    with CliNode(f'_ros2cli_requester_{package}_{name}') as cli:
        client = cli.node.create_client(srv, args.service_name)
        if not client.service_is_ready():
            print('waiting for service to become available...')
            cli.wait_until(client.service_is_ready, timeout_s=float('inf'))
        while cli.ok():
            print('requester: making request: %r\n' % request)
            last_call = time.monotonic()
            future = client.call_async(request)
            cli.spin_until_future(future)
            if future.result() is None:
                return 'Exception while calling service: %r' % future.exception()
            print('response:\n%r\n' % future.result())
            if args.rate is None:
                return 0
            time.sleep(max(0.0, last_call + 1.0 / args.rate - time.monotonic()))
    return 0
