"""Foxglove WebSocket servers for both protocol versions behind one address (no rclpy).

Viewers speak one of two subprotocols: current Foxglove ``foxglove.sdk.v1`` (served by the
``foxglove-sdk`` package, which refuses other subprotocols with HTTP 400), and Lichtblick, older
Foxglove Studio and ``@foxglove/ws-protocol`` ``foxglove.websocket.v1`` (served by the
``foxglove-websocket`` package, Foxglove's older Python server). ``LiveServers`` runs both on
loopback ports of their own and, on the address users connect to (``host``:``port``), a router
that reads each client's HTTP upgrade request, picks the server from its
``Sec-WebSocket-Protocol`` offer (sdk.v1 first when a client offers both) and then passes the
bytes through both ways; a request offering neither gets HTTP 400 naming the two it may ask.
So every viewer uses the same URL, and each protocol is the work of its own library.

Both servers are read-only: they advertise no capability (no client publishing, no parameters,
no services), so a viewer cannot send anything into the graph.

``add_channel`` advertises one channel on both servers; ``log`` sends one payload (bytes) on
both, stamped with ``log_time_ns`` (to websocket.v1 clients at the next ``flush``: one wake-up of
its thread per batch, none while no such client is connected). The sdk.v1 server queues at most ``message_backlog_size``
messages per client and drops the oldest; for websocket.v1 at most ``LEGACY_BACKLOG`` sends wait
for slow clients, later messages are dropped (``legacy_dropped``) until they drain.
"""
from __future__ import annotations

import asyncio
import base64
import logging
import threading
from contextlib import suppress
from dataclasses import dataclass

import foxglove
from foxglove_websocket.server import FoxgloveServer

SDK_SUBPROTOCOL = "foxglove.sdk.v1"
LEGACY_SUBPROTOCOL = "foxglove.websocket.v1"
LOOPBACK = "127.0.0.1"
REQUEST_LIMIT = 64 * 1024
"""Largest HTTP upgrade request the router reads [bytes]."""
LEGACY_BACKLOG = 256
START_TIMEOUT_S = 30.0
PIPE_CHUNK = 64 * 1024


def chosen_subprotocol(request_head: bytes) -> str | None:
    """The subprotocol the router serves for an HTTP upgrade request, or None.

    Every ``Sec-WebSocket-Protocol`` header counts (a client may send several, each a
    comma-separated list); ``foxglove.sdk.v1`` and its minor versions (``foxglove.sdk.v1.1``) go
    to the SDK server, ``foxglove.websocket.v1`` to the older one."""
    offered = []
    for line in request_head.decode("latin-1").split("\r\n")[1:]:
        name, _, value = line.partition(":")
        if name.strip().lower() == "sec-websocket-protocol":
            offered += [p.strip() for p in value.split(",")]
    if any(p == SDK_SUBPROTOCOL or p.startswith(SDK_SUBPROTOCOL + ".") for p in offered):
        return SDK_SUBPROTOCOL
    if LEGACY_SUBPROTOCOL in offered:
        return LEGACY_SUBPROTOCOL
    return None


@dataclass
class LiveChannel:
    """One channel advertised on both servers."""

    topic: str
    sdk: foxglove.Channel
    legacy_id: int


class LiveServers:
    """The two Foxglove servers and the router in front of them (see the module docstring)."""

    def __init__(self, host: str = LOOPBACK, port: int = 8765, name: str = "live_view",
                 message_backlog_size: int = 1024):
        self.context = foxglove.Context()
        self.sdk = foxglove.start_server(name=name, host=LOOPBACK, port=0, context=self.context,
                                         capabilities=[],
                                         message_backlog_size=message_backlog_size)
        self.legacy_dropped = 0
        self.connections = {SDK_SUBPROTOCOL: 0, LEGACY_SUBPROTOCOL: 0, None: 0}
        self._pending, self._batch = 0, []
        self._loop = asyncio.new_event_loop()
        self._thread = threading.Thread(target=self._loop.run_forever, name="live_view_ws",
                                        daemon=True)
        self._thread.start()
        try:
            self._call(self._start(host, port, name))
        except BaseException:
            self.close()
            raise

    def _call(self, coroutine):
        return asyncio.run_coroutine_threadsafe(coroutine, self._loop).result(START_TIMEOUT_S)

    async def _start(self, host: str, port: int, name: str) -> None:
        logger = logging.getLogger("live_view.websocket_v1")
        logger.setLevel(logging.WARNING)
        self.legacy = FoxgloveServer(LOOPBACK, 0, name, capabilities=[], logger=logger)
        self.legacy.start()
        opened = await self.legacy.wait_opened()
        self.legacy_port = opened.sockets[0].getsockname()[1]
        try:
            self.router = await asyncio.start_server(self._route, host, port)
        except OSError as err:
            raise ValueError(f"cannot serve on {host}:{port}: {err.strerror or err}") from err
        self.host, self.port = host, self.router.sockets[0].getsockname()[1]

    @property
    def url(self) -> str:
        return f"ws://{self.host}:{self.port}"

    # -- channels ------------------------------------------------------------------------------
    def add_channel(self, topic: str, schema_name: str, schema_encoding: str, schema: bytes,
                    message_encoding: str) -> LiveChannel:
        """Advertise ``topic`` on both servers (schema bytes: JSON schema text, or a protobuf
        FileDescriptorSet, which websocket.v1 carries base64-encoded)."""
        sdk = foxglove.Channel(topic, message_encoding=message_encoding, context=self.context,
                               schema=foxglove.Schema(name=schema_name, encoding=schema_encoding,
                                                      data=schema))
        text = schema.decode() if schema_encoding == "jsonschema" else \
            base64.b64encode(schema).decode()
        legacy_id = self._call(self.legacy.add_channel({
            "topic": topic, "encoding": message_encoding, "schemaName": schema_name,
            "schema": text, "schemaEncoding": schema_encoding}))
        return LiveChannel(topic, sdk, legacy_id)

    def log(self, channel: LiveChannel, payload: bytes, log_time_ns: int) -> None:
        """Send on sdk.v1 now; keep for websocket.v1 until ``flush`` (when a client is there)."""
        channel.sdk.log(payload, log_time=log_time_ns)
        if self.legacy._clients:  # a tuple the server's thread replaces whole: safe to read
            self._batch.append((channel.legacy_id, log_time_ns, payload))

    def flush(self) -> None:
        """Hand what ``log`` kept to the websocket.v1 server's thread, in one wake-up."""
        if self._batch:
            batch, self._batch = self._batch, []
            self._loop.call_soon_threadsafe(self._send_legacy, batch)

    def _send_legacy(self, batch: list) -> None:
        for channel_id, log_time_ns, payload in batch:
            if not any(channel_id in c.subscriptions_by_channel for c in self.legacy._clients):
                continue
            if self._pending >= LEGACY_BACKLOG:
                self.legacy_dropped += 1
                continue
            self._pending += 1
            task = self._loop.create_task(
                self.legacy.send_message(channel_id, log_time_ns, payload))
            task.add_done_callback(self._sent)

    def _sent(self, _task) -> None:
        self._pending -= 1

    # -- router --------------------------------------------------------------------------------
    async def _route(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        try:
            head = await reader.readuntil(b"\r\n\r\n")
        except (asyncio.IncompleteReadError, asyncio.LimitOverrunError, ConnectionError):
            writer.close()
            return
        protocol = chosen_subprotocol(head)
        self.connections[protocol] += 1
        if protocol is None:
            body = (f"live_view serves the WebSocket subprotocols {SDK_SUBPROTOCOL} and"
                    f" {LEGACY_SUBPROTOCOL}; the request asked for neither\n").encode()
            writer.write(b"HTTP/1.1 400 Bad Request\r\nContent-Type: text/plain\r\n"
                         b"Content-Length: %d\r\nConnection: close\r\n\r\n" % len(body) + body)
            with suppress(ConnectionError):
                await writer.drain()
            writer.close()
            return
        port = self.sdk.port if protocol == SDK_SUBPROTOCOL else self.legacy_port
        try:
            up_reader, up_writer = await asyncio.open_connection(LOOPBACK, port)
        except OSError:
            writer.close()
            return
        up_writer.write(head)
        await asyncio.gather(self._pipe(reader, up_writer), self._pipe(up_reader, writer))

    @staticmethod
    async def _pipe(reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        with suppress(ConnectionError, asyncio.CancelledError):
            while data := await reader.read(PIPE_CHUNK):
                writer.write(data)
                await writer.drain()
        with suppress(ConnectionError, RuntimeError):
            writer.close()

    # -- shutdown ------------------------------------------------------------------------------
    async def _stop(self) -> None:
        router = getattr(self, "router", None)
        if router is not None:
            router.close()
        legacy = getattr(self, "legacy", None)
        if legacy is not None:
            legacy.close()
            await legacy.wait_closed()
        for task in asyncio.all_tasks():
            if task is not asyncio.current_task():
                task.cancel()

    def close(self) -> None:
        if self._thread.is_alive():
            with suppress(Exception):
                asyncio.run_coroutine_threadsafe(self._stop(), self._loop).result(10)
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(10)
        self.sdk.stop()
