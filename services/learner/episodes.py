"""What the learner's modes share: each decision's state tuple and the sim/reset requests."""

from __future__ import annotations

import numpy as np

from roboinfant import msgs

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
