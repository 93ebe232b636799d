"""A bumper: each frame of the tracker's obstacle memory, a stop proposal on behavior/bumper,
active while a remembered obstacle in front is within --distance; that distance on bumper/nearest.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from roboinfant import api


@api.message
class Nearest(api.Message):
    """The nearest remembered obstacle in front (bumper/nearest)."""

    TYPE: ClassVar[str] = "bumper.Nearest"
    distance: float = api.field("float", "camera to its edge, camera heights; -1: none", lo=-1.0)
    stop: bool = api.field("bool", "whether the bumper proposes to stop")


@dataclass(frozen=True)
class Config:
    """The bumper's flags."""

    distance: float = api.option("stop when an obstacle's edge is this near the camera, in "
                                 "camera heights", 1.2)


class Bumper:
    """tracker/obstacles in; behavior/bumper and bumper/nearest out."""

    inputs = ("tracker/obstacles",)
    outputs = ("behavior/bumper", "bumper/nearest")

    def __init__(self, cfg: Config) -> None:
        self.distance, self.out = cfg.distance, api.Outbox()

    def __call__(self, inputs: api.Inputs, now: float) -> None:
        """Propose a stop while an obstacle in front is within the distance."""
        obs = api.part(inputs, "tracker/obstacles", api.ObstacleCandidates)
        ahead = obs.memory[obs.memory[:, 0] > 0]
        gaps = np.hypot(ahead[:, 0], ahead[:, 1]) - ahead[:, 2]
        near = max(float(gaps.min()), 0.0) if len(gaps) else -1.0
        stop, head = 0.0 <= near <= self.distance, dict(t=obs.t, seq=0, frame_seq=obs.frame_seq)
        self.out.put("behavior/bumper", api.BehaviorProposal(
            **head, behavior="bumper", action=api.STOP_ACTION,
            values=np.zeros(api.N_ACTIONS, np.float32), active=stop))
        self.out.put("bumper/nearest", Nearest(**head, distance=near, stop=stop))


STEP = Bumper
STREAMS = (
    api.stream("behavior/bumper", api.BehaviorProposal, "the bumper's stop proposal",
               subscribers=("arbiter",)),
    api.stream("bumper/nearest", Nearest, "the nearest remembered obstacle in front"),
)
