"""What the `ros2 bag` verbs share, without a graph: types, QoS, record cutting, info text."""
import time

from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.typesys import get_typestore, Stores
from ros2cli_lite import bag_info
from ros2cli_lite.bag_storage import playback_qos, qos_to_bag, subscription_qos, TypeLibrary
from ros2cli_lite.interfaces import CliError
import pytest


def test_types_missing_from_the_store_are_learned_from_installed_msg_files():
    reference = get_typestore(Stores.ROS2_JAZZY)
    for msgtype in ('sensor_msgs/msg/JointState', 'diagnostic_msgs/msg/DiagnosticArray'):
        library = TypeLibrary()
        library.store = get_typestore(Stores.EMPTY)        # knows nothing: all from .msg files
        text, digest = library.msgdef(msgtype)
        assert text == reference.generate_msgdef(msgtype, ros_version=2)[0]
        assert digest == reference.hash_rihs01(msgtype)
    with pytest.raises(CliError, match='No message definition'):
        TypeLibrary().msgdef('no_such_pkg/msg/Thing')


def test_subscription_adapts_to_every_publisher_and_play_to_the_recorded_offers():
    reliable = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE)
    best_effort = QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
    latched = QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    assert subscription_qos([reliable]).reliability == ReliabilityPolicy.RELIABLE
    assert subscription_qos([reliable, best_effort]).reliability == \
        ReliabilityPolicy.BEST_EFFORT
    assert subscription_qos([latched]).durability == DurabilityPolicy.TRANSIENT_LOCAL
    assert subscription_qos([latched, reliable]).durability == DurabilityPolicy.VOLATILE
    played = playback_qos([qos_to_bag(best_effort)])
    assert played.reliability == ReliabilityPolicy.BEST_EFFORT and played.depth == 10
    played = playback_qos([qos_to_bag(latched)])
    assert played.durability == DurabilityPolicy.TRANSIENT_LOCAL
    mixed = playback_qos([qos_to_bag(best_effort), qos_to_bag(reliable)])
    assert mixed.reliability == ReliabilityPolicy.RELIABLE       # rosbag2's fallback
    stored = qos_to_bag(QoSProfile(depth=7))
    assert stored.depth == 7 and stored.deadline == (0, 0)       # rclpy's default: none


def test_recorder_cuts_padding_but_keeps_every_message_byte():
    from sensor_msgs.msg import JointState
    padded = serialize_message(JointState(name=['esc1'], effort=[1500.0]))
    trim = TypeLibrary().trimmer('sensor_msgs/msg/JointState')
    cut = trim(padded)
    assert len(cut) < len(padded) and padded.startswith(cut)
    store = get_typestore(Stores.ROS2_JAZZY)
    with pytest.raises(Exception):
        store.deserialize_cdr(padded, 'sensor_msgs/msg/JointState')
    assert list(store.deserialize_cdr(cut, 'sensor_msgs/msg/JointState').effort) == [1500.0]
    assert trim(b'\x00\x01\x00\x00\x01') == b'\x00\x01\x00\x00\x01'   # not parseable: as is


def test_info_formats_sizes_and_times_as_rosbag2():
    assert bag_info.format_file_size(999) == '999 B'
    assert bag_info.format_file_size(117760) == '115.0 KiB'
    assert bag_info.format_file_size(3 * 1024 ** 3) == '3.0 GiB'
    assert bag_info.format_seconds(29_980_000_000) == '29.980000000'
    ns = 1_700_000_000_123_456_789
    local = time.localtime(1_700_000_000)
    text = bag_info.format_time_point(ns)
    assert text.endswith(f'{local.tm_hour:02d}:{local.tm_min:02d}:{local.tm_sec:02d}'
                         '.123456789 (1700000000.123456789)')
    assert text.startswith(time.strftime('%b ', local) + f'{local.tm_mday:2d} ')
