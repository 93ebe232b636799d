"""Subsumption over behaviour proposals (§5): the highest-priority active behaviour wins."""

from __future__ import annotations

from dataclasses import dataclass

from roboinfant.runtime.config import doc
from roboinfant.science.actions import STOP_ACTION

__all__ = ["STOP_ACTION", "ArbiterConfig", "subsume"]


@dataclass
class ArbiterConfig:
    """Arbiter service settings."""

    priority: tuple[str, ...] = doc("behaviours from highest to lowest priority", ("babble",))

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if not self.priority or len(set(self.priority)) != len(self.priority):
            raise ValueError("--priority needs distinct behaviour names")


def subsume(priority: tuple[str, ...], proposals: dict[str, tuple[int, bool]]
            ) -> tuple[int, str]:
    """Subsumption over one frame's proposals (§5): (action, behaviour) of the first behaviour
    in ``priority`` that is active, or (STOP_ACTION, "none") when none is. ``proposals`` holds
    every behaviour's (action, active) for the frame: the runtime's join hands over a frame
    only once all have proposed, so a higher behaviour that has not spoken yet blocks it."""
    for name in priority:
        action, active = proposals[name]
        if active:
            return action, name
    return STOP_ACTION, "none"
