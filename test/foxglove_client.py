"""A plain Foxglove WebSocket client (the protocol's JSON + binary frames over `websockets`).

Written from the protocol description, not from the server's library, so the tests see what a
Foxglove app would: serverInfo, advertise (channels with their schemas), subscribe, then binary
message-data frames (opcode 1: uint32 subscription id, uint64 log time [ns], payload) and
time frames (opcode 2: uint64 time [ns]). CDR payloads are decoded with mcap-ros2-support's
dynamic decoder built from the *advertised* ros2msg schema; JSON payloads with json.
"""
import json
import struct
import time

from websockets.sync.client import connect

SUBPROTOCOLS = ['foxglove.sdk.v1', 'foxglove.websocket.v1']


class FoxgloveClient:
    """One connection: the advertised channels, the subscriptions, the messages received."""

    def __init__(self, url, timeout_s=60.0, subprotocols=SUBPROTOCOLS):
        deadline = time.monotonic() + timeout_s
        while True:
            try:
                self.ws = connect(url, subprotocols=list(subprotocols), open_timeout=5)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.2)
        self.server_info = None
        self.channels = {}            # id -> advertised channel (dict)
        self.subscriptions = {}       # subscription id -> channel id
        self.messages = []            # (topic, log time [ns], receive time [ns], payload)
        self.times = []               # server time frames [ns]
        self._decoders = {}

    def close(self):
        """Close the connection."""
        self.ws.close()

    def topics(self):
        """Return {topic: channel} of the advertised channels."""
        return {c['topic']: c for c in self.channels.values()}

    def pump(self, seconds, until=None):
        """Receive for `seconds` (or until `until()` is true); return True if `until` held."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            if until is not None and until():
                return True
            try:
                frame = self.ws.recv(timeout=max(0.01, min(0.2, deadline - time.monotonic())))
            except TimeoutError:
                continue
            received = time.time_ns()
            if isinstance(frame, str):
                self._on_text(json.loads(frame))
            else:
                self._on_binary(frame, received)
        return until is not None and until()

    def _on_text(self, doc):
        op = doc.get('op')
        if op == 'serverInfo':
            self.server_info = doc
        elif op == 'advertise':
            for channel in doc['channels']:
                self.channels[channel['id']] = channel
        elif op == 'unadvertise':
            for cid in doc['channelIds']:
                self.channels.pop(cid, None)

    def _on_binary(self, frame, received):
        if frame[0] == 1:
            sub_id, log_time = struct.unpack_from('<IQ', frame, 1)
            cid = self.subscriptions.get(sub_id)
            if cid in self.channels:
                self.messages.append((self.channels[cid]['topic'], log_time, received,
                                      bytes(frame[13:])))
        elif frame[0] == 2:
            self.times.append(struct.unpack_from('<Q', frame, 1)[0])

    def subscribe(self, topics):
        """Subscribe to the advertised channels of `topics` (None: all), once each."""
        subs = []
        subscribed = set(self.subscriptions.values())
        for cid, channel in self.channels.items():
            if cid in subscribed:
                continue
            if topics is None or channel['topic'] in topics:
                sub_id = len(self.subscriptions) + 1
                self.subscriptions[sub_id] = cid
                subs.append({'id': sub_id, 'channelId': cid})
        if subs:
            self.ws.send(json.dumps({'op': 'subscribe', 'subscriptions': subs}))
        return len(subs)

    def decode(self, topic, payload):
        """Decode a payload of `topic` with its advertised schema (CDR/ros2msg or JSON)."""
        channel = self.topics()[topic]
        if channel['encoding'] == 'json':
            return json.loads(payload)
        assert channel['encoding'] == 'cdr' and channel['schemaEncoding'] == 'ros2msg'
        if topic not in self._decoders:
            from mcap_ros2._dynamic import generate_dynamic
            self._decoders[topic] = generate_dynamic(
                channel['schemaName'], channel['schema'])[channel['schemaName']]
        return self._decoders[topic](payload)

    def received(self, topic):
        """Return [(log time, receive time, payload)] of `topic`."""
        return [(t, r, p) for name, t, r, p in self.messages if name == topic]
