"""
Replay a rosbag2 folder through the live view's Foxglove channels with its recorded timing.

The schema of each topic is the bag's own message definition (so a bag of any types replays),
messages keep their recorded log times, the server's clock (Capability.Time) follows the bag,
and the wall-clock pace is the recorded one divided by `rate`. With `started` (an Event, set by
the live view on a client's first subscription) the channels are advertised at once and the
first pass waits for it, so a viewer that connects late still sees the bag from its start.
"""
from pathlib import Path
import time

import foxglove
from rosbags.rosbag2 import Reader

TIME_EVERY_NS = 50_000_000          # how often clients are told the server time [ns of bag]
# A client subscribes to its channels one message each: the replay starts this long after the
# first, so the others are in place (one of 100 messages was lost without it, under load).
SUBSCRIBE_GRACE_S = 0.5


def replay(feed, server, path, rate, loop, stop, log=print, started=None):
    """Play the bag at `path` into `feed` until its end (or forever with `loop`, or `stop`)."""
    with Reader(Path(path)) as reader:
        for c in reader.connections:
            schema = foxglove.Schema(name=c.msgtype, encoding='ros2msg',
                                     data=c.msgdef.data.encode())
            feed.add_topic(c.topic, c.msgtype, schema=schema)
        log(f'replaying {path}: {reader.message_count} messages, '
            f'{reader.duration * 1e-9:.1f} s, rate {rate:g}{", looped" if loop else ""}')
        if started is not None and not started.is_set():
            log('replay waits for a client to subscribe')
            while not (started.wait(0.1) or stop.is_set()):
                pass
            if stop.wait(SUBSCRIBE_GRACE_S):
                return
            log('a client subscribed: replay starts')
        while not stop.is_set():
            _play_once(feed, server, reader, rate, stop)
            if not loop:
                break
    log(f'replay of {path} finished')


def _play_once(feed, server, reader, rate, stop):
    start_ns = reader.start_time
    wall0 = time.monotonic()
    next_time_ns = start_ns
    for connection, log_ns, data in reader.messages():
        due = wall0 + (log_ns - start_ns) * 1e-9 / rate
        while True:
            wait = due - time.monotonic()
            if wait <= 0 or stop.wait(min(wait, 0.1)):
                break
        if stop.is_set():
            return
        if log_ns >= next_time_ns:
            server.broadcast_time(log_ns)
            next_time_ns = log_ns + TIME_EVERY_NS
        feed.on_message(connection.topic, bytes(data), log_ns)
