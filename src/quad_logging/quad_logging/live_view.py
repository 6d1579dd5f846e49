"""
The live_view node: a Foxglove WebSocket server showing the running graph (or a bag).

Open Foxglove (app or browser), "Open connection" -> Foxglove WebSocket ->
ws://<host>:<port> (default ws://127.0.0.1:8765), and import the layout
config/foxglove/stand_layout.json: attitude vs setpoint per axis, the four ESC pulses, the
adaptive gains, link health and the stand in 3D.

Live (default): every topic that has a publisher is found (again every discovery_period_s) and
subscribed as raw CDR with a best-effort reader (a viewer must never hold back the control loop;
reliable for latched topics and the setpoint schedule), and passed through unchanged
with its ros2msg schema (quad_logging.live_feed). Replay (`bag:=<rosbag2 folder>`): the bag's
messages go out with their recorded timing scaled by `rate` (and `loop`), the server's time
following the bag, from the first time a client subscribes to one of its channels (a replay
that started with the node was mostly over before anyone connected).

The SDK's server listens on a loopback port of its own; clients connect to a front
(quad_logging.live_front) on host:port that accepts both subprotocols Foxglove clients offer,
`foxglove.sdk.v1` and `foxglove.websocket.v1` (the SDK alone refuses the second with HTTP 400).
"""
import importlib
from pathlib import Path
import threading
import time

import foxglove
from foxglove.websocket import Capability
import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.topic_or_service_is_hidden import topic_or_service_is_hidden
from rcl_interfaces.msg import ParameterDescriptor

from quad_attitude_control import interface as itf
from quad_attitude_control.spinning import spin_until_shutdown
from quad_logging.live_feed import LiveFeed, known_type
from quad_logging.live_front import WebSocketFront

# name: (default, description); the one place the node's parameters are declared.
PARAMETERS = {
    'host': ('127.0.0.1', 'Address the WebSocket server binds to (0.0.0.0: every interface).'),
    'port': (8765, 'TCP port of the WebSocket server (0: any free port, logged).'),
    'bag': ('', 'A rosbag2 folder to replay instead of the live graph (empty: live).'),
    'rate': (1.0, 'Replay speed, a factor of the recorded timing (> 0).'),
    'loop': (False, 'Replay the bag again from the start at its end.'),
    'discovery_period_s': (1.0, 'How often new topics are looked for [s] (> 0).'),
}
VIEWER_DEPTH = 10


def message_class(msgtype):
    """Return the Python class of 'pkg/msg/Name' (ImportError/AttributeError if missing)."""
    pkg, kind, name = msgtype.split('/')
    return getattr(importlib.import_module(f'{pkg}.{kind}'), name)


class FirstSubscription:
    """A foxglove ServerListener that sets `event` when a client first subscribes."""

    def __init__(self):
        """Start unset."""
        self.event = threading.Event()

    def on_subscribe(self, client, channel):
        """Note that a client subscribed to a channel."""
        self.event.set()


class LiveView(Node):
    """Subscribe to the graph's topics (or read a bag) and serve them to Foxglove clients."""

    def __init__(self):
        """Declare parameters, start the server, then discover topics or start the replay."""
        super().__init__('live_view')
        values = {}
        for name, (default, description) in PARAMETERS.items():
            values[name] = self.declare_parameter(
                name, default, ParameterDescriptor(description=description)).value
        if values['rate'] <= 0 or values['discovery_period_s'] <= 0:
            raise ValueError('rate and discovery_period_s must be positive.')
        replay = bool(values['bag'])
        if replay and not (Path(values['bag']) / 'metadata.yaml').is_file():
            raise ValueError(f"bag:={values['bag']} is not a rosbag2 folder (no metadata.yaml);"
                             ' give the folder `ros2 bag record -o` or `make demo` wrote.')
        self.feed = LiveFeed()
        self.subscribed = set()
        self._warned = set()
        self.listener = FirstSubscription()
        self.server = foxglove.start_server(
            name='quad stand live view', host='127.0.0.1', port=0,
            capabilities=[Capability.Time] if replay else [], context=self.feed.context,
            server_listener=self.listener)
        try:
            self.front = WebSocketFront(values['host'], values['port'], self.server.port)
        except RuntimeError as exc:
            self.server.stop()
            raise RuntimeError(f'cannot serve on {values["host"]}:{values["port"]} ({exc}); '
                               'choose another port with -p port:=N.') from None
        self.get_logger().info(
            f'Foxglove WebSocket server on ws://{values["host"]}:{self.front.port}')
        self._stop = threading.Event()
        self._replay = None
        if replay:
            self._replay = threading.Thread(
                target=self._play_bag, args=(values['bag'], values['rate'], values['loop']),
                daemon=True)
            self._replay.start()
        else:
            self.discover()
            self.create_timer(values['discovery_period_s'], self.discover)

    def discover(self):
        """Subscribe to every published topic not yet served."""
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscribed or topic_or_service_is_hidden(topic):
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            if len(types) != 1 or not known_type(types[0]):
                if topic not in self._warned:
                    self._warned.add(topic)
                    self.get_logger().warn(
                        f'{topic} [{", ".join(types)}]: no single known message type; '
                        'not served.')
                continue
            try:
                msg_class = message_class(types[0])
            except (ImportError, AttributeError, ValueError):
                self._warned.add(topic)
                self.get_logger().warn(f'{topic}: {types[0]} is not installed; not served.')
                continue
            self._subscribe(topic, types[0], msg_class, publishers)

    def _subscribe(self, topic, msgtype, msg_class, publishers):
        # Best effort, except: latched topics (every publisher transient local, e.g. a
        # description), whose history only a reliable reader gets, and the setpoint schedule,
        # sent ahead of time in one burst that must arrive whole (interface.py: keep last 100).
        reliable = all(p.qos_profile.reliability == ReliabilityPolicy.RELIABLE
                       for p in publishers)
        durable = reliable and all(
            p.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in publishers)
        schedule = reliable and topic == itf.absolute(itf.SETPOINT_TOPIC)
        qos = QoSProfile(history=HistoryPolicy.KEEP_LAST,
                         depth=itf.SETPOINT_QOS_DEPTH if schedule else VIEWER_DEPTH,
                         reliability=ReliabilityPolicy.RELIABLE if durable or schedule
                         else ReliabilityPolicy.BEST_EFFORT,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL if durable
                         else DurabilityPolicy.VOLATILE)
        self.feed.add_topic(topic, msgtype)
        on_message = self.feed.on_message

        def callback(data, topic=topic):
            error = on_message(topic, data, time.time_ns())
            if error is not None and topic not in self._warned:
                self._warned.add(topic)
                self.get_logger().warn(f'{error} (passed through; derived channels skipped)')

        self.create_subscription(msg_class, topic, callback, qos, raw=True)
        self.subscribed.add(topic)
        self.get_logger().info(f'serving {topic} [{msgtype}]')

    def _play_bag(self, path, rate, loop):
        from quad_logging.live_replay import replay
        try:
            replay(self.feed, self.server, path, rate, loop, self._stop,
                   log=self.get_logger().info, started=self.listener.event)
        except Exception as exc:        # a bad bag: say so, keep the server up
            self.get_logger().error(f'cannot replay {path}: {exc}')

    def stop(self):
        """Stop the replay and the server."""
        self._stop.set()
        if self._replay is not None:
            self._replay.join(timeout=2.0)
        self.front.stop()
        self.server.stop()


def main(args=None):
    """Run the node until Ctrl-C."""
    rclpy.init(args=args)
    try:
        node = LiveView()
    except (ValueError, RuntimeError) as exc:
        print(f'live_view: {exc}', flush=True)
        rclpy.try_shutdown()
        return 1
    try:
        # EventsExecutor: ~1/3 of the SingleThreadedExecutor's cost per message (spinning.py)
        spin_until_shutdown(node)
    finally:
        node.stop()
    return 0
