"""
What the `ros2 bag` verbs share: message definitions, QoS in rosbag2's form, rosbag2's log lines.

Bags are rosbag2 folders (metadata.yaml version 9 + one MCAP file) written and read with the
rosbags library. A type's message definition (the ros2msg text MCAP stores as its schema)
comes from rosbags' Jazzy type store; types it does not know are read from the `.msg` files
the installed interface packages ship under `share/<pkg>/msg/` (found through the ament index),
so any node's topics can be recorded, not only ours.
"""
import os
from pathlib import Path
import sys
import time

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy
from rclpy.qos import HistoryPolicy
from rclpy.qos import LivelinessPolicy
from rclpy.qos import QoSProfile
from rclpy.qos import ReliabilityPolicy
from rosbags.interfaces import Nodetype
from rosbags.interfaces import Qos
from rosbags.interfaces import QosDurability
from rosbags.interfaces import QosHistory
from rosbags.interfaces import QosLiveliness
from rosbags.interfaces import QosReliability
from rosbags.interfaces import QosTime
from rosbags.typesys import get_types_from_msg
from rosbags.typesys import get_typestore
from rosbags.typesys import Stores
from ros2cli_lite.interfaces import CliError

# rosbag2's default subscription/publisher depth (Rosbag2QoS: keep last 10).
DEFAULT_DEPTH = 10


def log(level, logger, text):
    """Print one rcutils-style log line on stderr: `[INFO] [<sec.nsec>] [logger]: text`."""
    sec, nsec = divmod(time.time_ns(), 1_000_000_000)
    print(f'[{level}] [{sec}.{nsec:09d}] [{logger}]: {text}', file=sys.stderr, flush=True)


def error_text(text):
    """Return ros2bag's error line (`[ERROR] [ros2bag]: ...`), which the verbs return."""
    return f'[ERROR] [ros2bag]: {text}'


class TypeLibrary:
    """A rosbags type store that learns installed message types it lacks on first use."""

    def __init__(self):
        self.store = get_typestore(Stores.ROS2_JAZZY)

    def ensure(self, msgtype):
        """Make `msgtype` ('pkg/msg/Name') known, with its dependencies; raise CliError if not."""
        if msgtype in self.store.fielddefs:
            return
        pending = [msgtype]
        while pending:
            name = pending.pop()
            if name in self.store.fielddefs:
                continue
            text = _find_msg_file(name).read_text()
            types = get_types_from_msg(text, name)
            self.store.register(types)
            for _, fields in types.values():
                pending.extend(_referenced_types(fields))

    def trimmer(self, msgtype):
        """
        Return a function giving a message's CDR bytes cut to the message's own length.

        Some publishers send up to 8 bytes of padding past the end of the message (rclpy's
        serialize_message buffer, published as bytes); rosbags and ros2 bag refuse such
        records, so the recorder stores them cut (~20-100 us per message). Bytes that do not
        parse as `msgtype` are returned unchanged.
        """
        self.ensure(msgtype)
        msgdef = self.store.get_msgdef(msgtype)
        store = self.store

        def trim(data):
            try:
                parse = msgdef.deserialize_cdr_le if data[1] else msgdef.deserialize_cdr_be
                _, end = parse(data[4:], 0, msgdef.cls, store)
            except Exception:           # not this type's CDR: keep what arrived
                return data
            return data[:4 + end]
        return trim

    def msgdef(self, msgtype):
        """Return (ros2msg text with dependencies, RIHS01 hash) of `msgtype`."""
        self.ensure(msgtype)
        text, _ = self.store.generate_msgdef(msgtype, ros_version=2)
        return text, self.store.hash_rihs01(msgtype)


def _referenced_types(fields):
    """Yield the message types a rosbags field list refers to (directly or as elements)."""
    for _, (kind, detail) in fields:
        if kind in (Nodetype.ARRAY, Nodetype.SEQUENCE):
            kind, detail = detail[0]
        if kind == Nodetype.NAME:
            yield detail


def _find_msg_file(msgtype):
    parts = msgtype.split('/')
    if len(parts) != 3:
        raise CliError(f"Invalid message type '{msgtype}'")
    pkg, kind, name = parts
    # the ament prefixes, then this Python's own prefix (the ROS 2 wheels install share/ there)
    prefixes = os.environ.get('AMENT_PREFIX_PATH', '').split(os.pathsep) + [sys.prefix]
    for prefix in prefixes:
        candidate = Path(prefix) / 'share' / pkg / kind / f'{name}.msg'
        if prefix and candidate.is_file():
            return candidate
    raise CliError(
        f"No message definition for '{msgtype}': install its interface package (a share/{pkg}/"
        f"{kind}/{name}.msg under AMENT_PREFIX_PATH) to record this topic")


def _to_qos_time(duration):
    sec, nsec = divmod(int(duration.nanoseconds), 1_000_000_000)
    return QosTime(sec, nsec)


def _to_duration(qos_time):
    return Duration(seconds=qos_time.sec, nanoseconds=qos_time.nsec)


def qos_to_bag(profile):
    """Return an rclpy QoSProfile (e.g. a publisher's offer) as the rosbags Qos a bag stores."""
    return Qos(
        history=QosHistory(int(profile.history)),
        depth=int(profile.depth),
        reliability=QosReliability(int(profile.reliability)),
        durability=QosDurability(int(profile.durability)),
        deadline=_to_qos_time(profile.deadline),
        lifespan=_to_qos_time(profile.lifespan),
        liveliness=QosLiveliness(int(profile.liveliness)),
        liveliness_lease_duration=_to_qos_time(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def subscription_qos(offers, depth=DEFAULT_DEPTH):
    """
    Return the recorder's subscription QoS for the publishers' `offers` (rclpy QoSProfiles).

    As rosbag2's adapt_request_to_offers: reliable only if every publisher is reliable,
    transient local only if every publisher is, so that every publisher is heard.
    """
    profile = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth)
    reliable = bool(offers) and all(o.reliability == ReliabilityPolicy.RELIABLE for o in offers)
    durable = bool(offers) and all(
        o.durability == DurabilityPolicy.TRANSIENT_LOCAL for o in offers)
    profile.reliability = ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT
    profile.durability = DurabilityPolicy.TRANSIENT_LOCAL if durable else DurabilityPolicy.VOLATILE
    return profile


def playback_qos(recorded, depth=DEFAULT_DEPTH):
    """
    Return the player's publisher QoS from a topic's recorded offers (rosbags Qos list).

    As rosbag2's adapt_offer_to_recorded_offers: the recorded reliability and durability when
    every recorded publisher agreed on them, else reliable + volatile; keep last `depth`, or
    the recorded depth when it is deeper (a setpoint schedule kept for late joiners).
    """
    profile = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth)
    profile.reliability = ReliabilityPolicy.RELIABLE
    profile.durability = DurabilityPolicy.VOLATILE
    if not recorded:
        return profile
    reliabilities = {q.reliability.value for q in recorded}
    durabilities = {q.durability.value for q in recorded}
    if len(reliabilities) == 1:
        profile.reliability = ReliabilityPolicy(reliabilities.pop())
    if len(durabilities) == 1:
        profile.durability = DurabilityPolicy(durabilities.pop())
    profile.depth = max(depth, max(q.depth for q in recorded))
    liveliness = {q.liveliness.value for q in recorded}
    if len(liveliness) == 1:
        profile.liveliness = LivelinessPolicy(liveliness.pop())
    return profile
