"""What the learner's modes share on the bus: each decision's state tuple, and sim/reset
requests asked from a worker thread."""

from __future__ import annotations

import queue
import threading
from collections.abc import Callable

import numpy as np

from roboinfant import bus, msgs

ZERO_VALUES = np.zeros(25, np.float32)  # a proposal's values where a behaviour has none


def publish_state(pub, t: float, frame_seq: int, behavior: str, state: int, prev: int,
                  reward: float, action: int) -> None:
    """One decision's tuple on learner/state (the situation is the state's 92-way part)."""
    pub.put(msgs.StateTuple(t=t, seq=0, frame_seq=frame_seq, behavior=behavior, state=state,
                            situation=state // 25 if state >= 0 else -1, prev_action=prev,
                            reward=reward, action=action))


def reset_request(env: str = "", seed: int = -1, start: tuple[float, float] | None = None,
                  parents: str = "") -> msgs.ResetRequest:
    """A sim/reset request: ``env`` (empty: keep), ``seed`` (-1: world_sim's), ``start``
    (distance, bearing of the ball), or ``parents`` (lem, whole: their choice)."""
    none = np.zeros(0)
    return msgs.ResetRequest(t=0.0, seq=0, frame_seq=-1, env=env, seed=seed, pose=none,
                             target=none, start=np.asarray(start if start else (), float),
                             parents=parents)


def reset_requests(node: bus.Node) -> Callable[[msgs.ResetRequest], None]:
    """A function that asks sim/reset for a new episode from a worker thread (a zenoh query
    must not block the callback that decided it)."""
    resets: queue.SimpleQueue = queue.SimpleQueue()

    def reset_worker() -> None:
        while not node.stop_event.is_set():
            try:
                req = resets.get(timeout=0.2)
            except queue.Empty:
                continue
            try:
                for reply in node.request("sim/reset", msgs.encode(req), timeout=5.0):
                    why = "no reply" if reply is None else ""
                    if reply is not None:
                        try:
                            ans = msgs.decode(reply, msgs.ResetReply)
                            why = "" if ans.ok else ans.error
                        except msgs.MessageError as exc:
                            why = f"unreadable reply: {exc}"
                    if why:
                        node.log.warning("sim/reset refused (%s): %s", why, req)
            except Exception as exc:  # the session closing under us at shutdown
                if not node.stop_event.is_set():
                    node.log.warning("sim/reset failed: %s", exc)

    worker = threading.Thread(target=reset_worker, daemon=True, name="resets")
    worker.start()
    node.on_close(lambda: worker.join(timeout=2.0))
    return resets.put
