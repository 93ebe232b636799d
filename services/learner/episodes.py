"""What the learner's modes share: the agent contract (each decision, each episode's end), the
decision's state tuple and the sim/reset requests."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roboinfant.messages import msgs

ZERO_VALUES = np.zeros(25, np.float32)  # a proposal's values where a behaviour has none


@dataclass(frozen=True)
class Decision:
    """One decision of an agent on the bus (pursuit's, or youth's behaviour in control), as
    learner/state publishes it: its state (-1: the contact's reward ending the episode), the
    action before it, its reward and its action (eq. (6)'s s, a, r)."""

    behavior: str
    state: int
    prev_action: int
    reward: float
    action: int


@dataclass(frozen=True)
class EpisodeEnd:
    """How an episode ended: whether its contact came, after how many frames, and how many
    collisions it had (a success is a contact with none, as the user counts)."""

    contact: bool
    frames: int
    collisions: int = 0

    @property
    def success(self) -> bool:
        """A contact in an episode with no collision."""
        return self.contact and self.collisions == 0


def state_tuple(t: float, frame_seq: int, d: Decision) -> msgs.StateTuple:
    """One decision's tuple for learner/state (the situation is the state's 92-way part)."""
    return msgs.StateTuple(t=t, seq=0, frame_seq=frame_seq, behavior=d.behavior, state=d.state,
                           situation=d.state // 25 if d.state >= 0 else -1,
                           prev_action=d.prev_action, reward=d.reward, action=d.action)


def reset_request(env: str = "", seed: int = -1, start: tuple[float, float] | None = None,
                  parents: str = "") -> msgs.ResetRequest:
    """A sim/reset request: ``env`` (empty: keep), ``seed`` (-1: world_sim's), ``start``
    (distance, bearing of the ball), or ``parents`` (lem, whole: their choice)."""
    none = np.zeros(0)
    return msgs.ResetRequest(t=0.0, seq=0, frame_seq=-1, env=env, seed=seed, pose=none,
                             target=none, start=np.asarray(start if start else (), float),
                             parents=parents)
