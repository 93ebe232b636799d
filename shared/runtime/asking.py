"""Asking a queryable from a step (sim/reset: a ResetRequest, a ResetReply back): on the bus
from a worker thread, in order (a zenoh query must not block the handler that decided it); a
refused or unreadable reply is one warning line, for whichever runtime asked."""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable
from typing import Any

from roboinfant.messages import msgs

Asker = Callable[[str, msgs.Message], None]


def refusal(reply: bytes | None) -> str:
    """Why a sim/reset reply refused ("" when it did not): no reply, unreadable, its error."""
    if reply is None:
        return "no reply"
    try:
        ans = msgs.decode(reply, msgs.ResetReply)
    except msgs.MessageError as exc:
        return f"unreadable reply: {exc}"
    return "" if ans.ok else ans.error


def warn_refused(log: logging.Logger, name: str, reply: bytes | None,
                 req: msgs.Message) -> None:
    """One warning line if ``reply`` refused ``req``."""
    why = refusal(reply)
    if why:
        log.warning("%s refused (%s): %s", name, why, req)


def threaded(node: Any) -> Asker:
    """``ask(name, msg)``: asked by ``node.request`` from a worker thread, in order; the thread
    is joined at the node's close."""
    todo: queue.SimpleQueue = queue.SimpleQueue()

    def worker() -> None:
        while not node.stop_event.is_set():
            try:
                name, req = todo.get(timeout=0.2)
            except queue.Empty:
                continue
            try:
                for reply in node.request(name, msgs.encode(req), timeout=5.0):
                    warn_refused(node.log, name, reply, req)
            except Exception as exc:  # the session closing under us at shutdown
                if not node.stop_event.is_set():
                    node.log.warning("%s failed: %s", name, exc)

    thread = threading.Thread(target=worker, daemon=True, name="asks")
    thread.start()
    node.on_close(lambda: thread.join(timeout=2.0))
    return lambda name, req: todo.put((name, req))
