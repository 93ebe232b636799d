"""Where the Foxglove views go: an MCAP file Foxglove opens (``roboinfant export foxglove``) or
Foxglove's WebSocket server, live while the robot runs (``roboinfant up --foxglove``).

Both use the foxglove-sdk: its typed channels write the Foxglove schemas (protobuf) and its
JSON channels carry the rest with their JSON Schemas; ``foxglove_view`` says what goes where.
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable
from typing import Any

import foxglove
from foxglove import channels as fch

from roboinfant.messages import msgs, topics
from roboinfant.recording import record
from roboinfant.tools.foxglove_view import Converter, json_schema


class Sink:
    """Channels on one foxglove context, opened on first use, one per topic."""

    def __init__(self, context: foxglove.Context, robot: str = topics.DEFAULT_ROBOT) -> None:
        self.context = context
        self.converter = Converter(robot)
        self.channels: dict[str, Any] = {}
        self.written = 0
        self._lock = threading.Lock()

    def _channel(self, topic: str, message: Any, cls: type[msgs.Message]) -> Any:
        ch = self.channels.get(topic)
        if ch is None:
            if isinstance(message, dict):
                ch = foxglove.Channel(topic, schema=json_schema(cls), context=self.context)
            else:
                typed = getattr(fch, type(message).__name__ + "Channel")
                ch = typed(topic, context=self.context)
            self.channels[topic] = ch
        return ch

    def write(self, stream: str, msg: msgs.Message, log_time_ns: int) -> None:
        """Log one roboinfant message as its Foxglove views (thread-safe)."""
        with self._lock:
            for topic, view in self.converter.convert(stream, msg):
                self._channel(topic, view, type(msg)).log(view, log_time=log_time_ns)
                self.written += 1


def export(src: str, dst: str, robot: str = topics.DEFAULT_ROBOT,
           progress: Callable[[], None] | None = None) -> record.ExportStats:
    """Write ``src``'s messages of ``robot`` as Foxglove views into a new MCAP ``dst`` (through
    ``dst.part``, renamed when done, so an existing ``dst`` survives a failure); RecordingError
    if ``src`` is not a recording. A damaged recording exports what came before the damage.
    ``progress`` hears each message read."""
    stats = record.ExportStats()
    part = dst + ".part"
    ctx = foxglove.Context()
    writer = foxglove.open_mcap(part, allow_overwrite=True, context=ctx)
    sink = Sink(ctx, robot)
    try:
        for stream, msg, log_time in record.decoded(src, robot, stats, progress):
            sink.write(stream, msg, log_time)
    except BaseException:
        writer.close()
        os.unlink(part)
        raise
    writer.close()
    os.replace(part, dst)
    stats.written, stats.topics = sink.written, sorted(sink.channels)
    return stats


class LiveView:
    """Foxglove's WebSocket server fed from the bus: every data stream of ``robot`` as it is
    published, converted as the export converts it. ``close`` stops both."""

    def __init__(self, session: Any, robot: str, port: int, host: str = "127.0.0.1",
                 say: Callable[[str], None] = print) -> None:
        self.context = foxglove.Context()
        self.server = foxglove.start_server(name=f"roboinfant {robot}", host=host, port=port,
                                            context=self.context)
        self.sink = Sink(self.context, robot)
        self.rejected = 0
        self._subs = []
        for stream in topics.BY_NAME:
            self._subs.append(session.declare_subscriber(
                topics.key(stream, robot), self._handler(stream)))
        self.port = self.server.port
        say(f"Foxglove live view: ws://{host}:{self.port} (Open connection -> Foxglove "
            "WebSocket; layout compose/foxglove_layout.json)")

    def _handler(self, stream: str) -> Callable[[Any], None]:
        def on_sample(sample: Any) -> None:
            try:
                msg = msgs.decode(sample.payload.to_bytes())
            except msgs.MessageError:
                self.rejected += 1
                return
            self.sink.write(stream, msg, foxglove_time_ns())
        return on_sample

    def close(self) -> None:
        """Undeclare the subscribers and stop the server."""
        for sub in self._subs:
            sub.undeclare()
        self._subs.clear()
        self.server.stop()


def foxglove_time_ns() -> int:
    """Wall-clock time for live messages, ns since the epoch."""
    import time
    return time.time_ns()
