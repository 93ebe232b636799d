"""What the learner's modes share on the bus: each decision's state tuple, the sim/reset
requests, and their asking from a worker thread."""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable

import numpy as np

from roboinfant import bus, msgs

ZERO_VALUES = np.zeros(25, np.float32)  # a proposal's values where a behaviour has none


def state_tuple(t: float, frame_seq: int, behavior: str, state: int, prev: int,
                reward: float, action: int) -> msgs.StateTuple:
    """One decision's tuple for learner/state (the situation is the state's 92-way part)."""
    return msgs.StateTuple(t=t, seq=0, frame_seq=frame_seq, behavior=behavior, state=state,
                           situation=state // 25 if state >= 0 else -1, prev_action=prev,
                           reward=reward, action=action)


def reset_request(env: str = "", seed: int = -1, start: tuple[float, float] | None = None,
                  parents: str = "") -> msgs.ResetRequest:
    """A sim/reset request: ``env`` (empty: keep), ``seed`` (-1: world_sim's), ``start``
    (distance, bearing of the ball), or ``parents`` (lem, whole: their choice)."""
    none = np.zeros(0)
    return msgs.ResetRequest(t=0.0, seq=0, frame_seq=-1, env=env, seed=seed, pose=none,
                             target=none, start=np.asarray(start if start else (), float),
                             parents=parents)


def asker(node: bus.Node) -> Callable[[str, msgs.Message], None]:
    """A function that asks a queryable (sim/reset: a ResetRequest, a ResetReply back) from a
    worker thread, in order: a zenoh query must not block the callback that decided it."""
    todo: queue.SimpleQueue = queue.SimpleQueue()

    def worker() -> None:
        while not node.stop_event.is_set():
            try:
                name, req = todo.get(timeout=0.2)
            except queue.Empty:
                continue
            try:
                for reply in node.request(name, msgs.encode(req), timeout=5.0):
                    why = "no reply" if reply is None else ""
                    if reply is not None:
                        try:
                            ans = msgs.decode(reply, msgs.ResetReply)
                            why = "" if ans.ok else ans.error
                        except msgs.MessageError as exc:
                            why = f"unreadable reply: {exc}"
                    if why:
                        node.log.warning("%s refused (%s): %s", name, why, req)
            except Exception as exc:  # the session closing under us at shutdown
                if not node.stop_event.is_set():
                    node.log.warning("%s failed: %s", name, exc)

    thread = threading.Thread(target=worker, daemon=True, name="asks")
    thread.start()
    node.on_close(lambda: thread.join(timeout=2.0))
    return lambda name, req: todo.put((name, req))
