"""`ros2 bag info`: print a bag's files, size, time span and topics as rosbag2 prints them."""
import argparse
from pathlib import Path
import time

from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError
from ros2cli_lite.bag_storage import error_text
import yaml

INDENT = ' ' * 19      # rosbag2: the longest field label ("Topic information: ") wide
SERVICE_EVENT_SUFFIX = '/_service_event'


def existing_bag(text):
    """Argparse type: a path that exists (ros2bag's check_path_exists)."""
    if not Path(text).exists():
        raise argparse.ArgumentTypeError(f"Bag path '{text}' does not exist!")
    return text


def add_verb(verbs):
    """Add `ros2 bag info <bag_path> [-t]`."""
    info = verbs.add_parser('info', help='Print information about a bag to the screen')
    info.add_argument('bag_path', type=existing_bag, help='Bag to open')
    info.add_argument(
        '-s', '--storage', default='', choices=['', 'mcap', 'sqlite3'],
        help='Storage implementation of bag. By default attempts to detect automatically.')
    info.add_argument(
        '-t', '--topic-name', action='store_true', help='Only display topic names.')
    info.set_defaults(_main=main)


def format_file_size(size):
    """Return rosbag2's size text: B without decimals, then KiB ... TiB with one."""
    units = ('B', 'KiB', 'MiB', 'GiB', 'TiB')
    value, index = float(size), 0
    while value >= 1024 and index < 4:
        value /= 1024
        index += 1
    return f'{value:.0f} {units[index]}' if index == 0 else f'{value:.1f} {units[index]}'


def format_seconds(ns):
    """Return `<sec>.<9 digits>` of a time or duration [ns]."""
    sec, nsec = divmod(int(ns), 1_000_000_000)
    return f'{sec}.{nsec:09d}'


def format_time_point(ns):
    """Return rosbag2's time text: local `Mon dd yyyy HH:MM:SS.nnnnnnnnn (sec.nnnnnnnnn)`."""
    sec, nsec = divmod(int(ns), 1_000_000_000)
    local = time.localtime(sec)
    date = time.strftime('%b ', local) + f'{local.tm_mday:2d}' + time.strftime(' %Y', local)
    return f'{date} {time.strftime("%H:%M:%S", local)}.{nsec:09d} ({format_seconds(ns)})'


def _is_service_event(topic, msgtype):
    return topic.endswith(SERVICE_EVENT_SUFFIX) and '/srv/' in msgtype and \
        msgtype.endswith('_Event')


def _topic_lines(reader):
    lines = []
    for connection in reader.connections:
        if _is_service_event(connection.topic, connection.msgtype):
            continue
        lines.append(
            f'Topic: {connection.topic} | Type: {connection.msgtype} | '
            f'Count: {connection.msgcount} | '
            f'Serialization Format: {connection.ext.serialization_format}')
    return lines


def format_bag(path, reader):
    """Return the text `ros2 bag info` prints for an open rosbags Reader on `path`."""
    meta = yaml.safe_load((Path(path) / 'metadata.yaml').read_text())
    meta = meta['rosbag2_bagfile_information']
    files = meta['relative_file_paths']
    size = sum((Path(path) / f).stat().st_size for f in files if (Path(path) / f).exists())
    start = int(meta['starting_time']['nanoseconds_since_epoch'])
    duration = int(meta['duration']['nanoseconds'])
    topics = _topic_lines(reader)
    events = sum(c.msgcount for c in reader.connections
                 if _is_service_event(c.topic, c.msgtype))
    out = ['', 'Files:             ' + ('\n' + INDENT).join(files)]
    out += [
        f'Bag size:          {format_file_size(size)}',
        f"Storage id:        {meta['storage_identifier']}",
        f"ROS Distro:        {meta.get('ros_distro') or 'unknown'}",
        f'Duration:          {format_seconds(duration)}s',
        f'Start:             {format_time_point(start)}',
        f'End:               {format_time_point(start + duration)}',
        f'Messages:          {reader.message_count - events}',
        'Topic information: ' + ('\n' + INDENT).join(topics),
        'Service:           0',
        'Service information: ',
    ]
    return '\n'.join(out)


def main(args):
    """Print the bag's summary (or only its topic names with -t)."""
    try:
        with Reader(Path(args.bag_path)) as reader:
            if args.topic_name:
                for connection in reader.connections:
                    if not _is_service_event(connection.topic, connection.msgtype):
                        print(connection.topic)
                return 0
            print(format_bag(args.bag_path, reader))
    except ReaderError as exc:
        return error_text(f"Could not read bag '{args.bag_path}': {exc}")
    return 0
