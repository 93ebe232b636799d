"""Subsumption over behaviour proposals (§5): the highest-priority active behaviour wins."""

from __future__ import annotations

from dataclasses import dataclass, field

from roboinfant.actions import STOP_ACTION
from roboinfant.config import doc

__all__ = ["STOP_ACTION", "ArbiterConfig", "Decision", "Subsumption"]



@dataclass
class ArbiterConfig:
    """Arbiter service settings."""

    priority: tuple[str, ...] = doc("behaviours from highest to lowest priority", ("babble",))

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if not self.priority or len(set(self.priority)) != len(self.priority):
            raise ValueError("--priority needs distinct behaviour names")


@dataclass(frozen=True)
class Decision:
    """The chosen action for one frame and the behaviour it came from."""

    frame_seq: int
    action: int
    source: str
    t: float


@dataclass
class Subsumption:
    """Collects proposals per frame; decides once the winner is known.

    Walking the priority list, the first behaviour that has proposed *and* is active wins; a
    behaviour that has not proposed yet for this frame blocks the decision (it may want control),
    unless a newer frame has started. If every behaviour is inactive, the robot stops.
    """

    priority: tuple[str, ...]
    pending: dict[int, dict[str, tuple[int, bool, float]]] = field(default_factory=dict)
    decided: int = -1

    def propose(self, behavior: str, frame_seq: int, action: int, active: bool,
                t: float) -> Decision | None:
        """Add a proposal; return the decision if this frame is now decided."""
        if behavior not in self.priority or frame_seq <= self.decided:
            return None
        props = self.pending.setdefault(frame_seq, {})
        props[behavior] = (action, active, t)
        for name in self.priority:
            if name not in props:
                return None
            act, is_active, _ = props[name]
            if is_active:
                return self._decide(frame_seq, act, name, t)
        return self._decide(frame_seq, STOP_ACTION, "none", t)

    def _decide(self, frame_seq: int, action: int, source: str, t: float) -> Decision:
        self.decided = frame_seq
        for k in [k for k in self.pending if k <= frame_seq]:
            del self.pending[k]
        return Decision(frame_seq, action, source, t)
