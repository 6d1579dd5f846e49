"""
The live view's WebSocket front: accepts both Foxglove subprotocols, relays to the SDK server.

foxglove-sdk 0.30.3's server selects only `foxglove.sdk.v1` in the handshake and answers a
client that offers only `foxglove.websocket.v1` with HTTP 400. `foxglove.websocket.v1` is the
subprotocol of the Foxglove WebSocket protocol specification (foxglove/ws-protocol), which the
Foxglove app offered before the SDK and ws-protocol clients still offer alone; the SDK's
`foxglove.sdk.v1` carries the same messages. This front listens on the user's host:port,
selects the first of the client's subprotocols it knows, opens one connection per client to
the SDK server on a loopback port (offering `foxglove.sdk.v1`) and relays every frame
unchanged both ways. A slow client slows its relay's reads, so the SDK server's per-client
backlog drops for it as it would without the front.
"""
import asyncio
import threading

from websockets.asyncio.client import connect
from websockets.asyncio.server import serve
from websockets.exceptions import ConnectionClosed

SUBPROTOCOLS = ('foxglove.sdk.v1', 'foxglove.websocket.v1')
UPSTREAM_SUBPROTOCOL = 'foxglove.sdk.v1'
START_TIMEOUT_S = 10.0


def select_subprotocol(connection, offered):
    """Return the first subprotocol the client offered that the front serves (else None)."""
    for name in offered:
        if name in SUBPROTOCOLS:
            return name
    return None


class WebSocketFront:
    """A WebSocket server on host:port relaying each client to ws://127.0.0.1:upstream_port."""

    def __init__(self, host, port, upstream_port):
        """Start the front in a thread of its own; raise RuntimeError if it cannot listen."""
        self.upstream = f'ws://127.0.0.1:{upstream_port}'
        self.port = None
        self._loop = asyncio.new_event_loop()
        self._server = None
        self._error = None
        self._ready = threading.Event()
        self._thread = threading.Thread(target=self._run, args=(host, port), daemon=True)
        self._thread.start()
        if not self._ready.wait(START_TIMEOUT_S) or self._error is not None:
            raise RuntimeError(str(self._error or 'the WebSocket front did not start'))

    def _run(self, host, port):
        asyncio.set_event_loop(self._loop)

        async def listen():
            return await serve(self._relay, host, port, select_subprotocol=select_subprotocol,
                               compression=None, max_size=None, ping_interval=None)
        try:
            self._server = self._loop.run_until_complete(listen())
        except OSError as exc:
            self._error = exc
            self._ready.set()
            return
        self.port = self._server.sockets[0].getsockname()[1]
        self._ready.set()
        self._loop.run_forever()

    async def _relay(self, client):
        if client.subprotocol is None:
            await client.close(1002, 'offer foxglove.sdk.v1 or foxglove.websocket.v1')
            return
        try:
            async with connect(self.upstream, subprotocols=[UPSTREAM_SUBPROTOCOL],
                               compression=None, max_size=None, ping_interval=None) as server:
                tasks = [asyncio.ensure_future(_pipe(client, server)),
                         asyncio.ensure_future(_pipe(server, client))]
                _, pending = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
                for task in pending:
                    task.cancel()
        except (OSError, ConnectionClosed):
            pass

    def stop(self):
        """Close the listening socket and every relay, then end the thread."""
        if self._server is None or not self._thread.is_alive():
            return

        async def close():
            self._server.close()
            await self._server.wait_closed()
            self._loop.stop()
        asyncio.run_coroutine_threadsafe(close(), self._loop)
        self._thread.join(timeout=5.0)


async def _pipe(source, sink):
    try:
        async for frame in source:
            await sink.send(frame)
    except ConnectionClosed:
        pass
