"""Subsumption over behaviour proposals (§5): the highest-priority active behaviour wins."""

from __future__ import annotations

from collections import deque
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


RECENT = 256  # decided frames remembered (a proposal for one of them is a late duplicate)
PENDING = 64  # undecided frames kept waiting for their other proposals


@dataclass
class Subsumption:
    """Collects proposals per frame; decides each frame once, as soon as the winner is known.

    Walking the priority list, the first behaviour that has proposed *and* is active wins; a
    behaviour that has not proposed yet for this frame blocks the decision (it may want control).
    If every behaviour is inactive, the robot stops. Frames are told apart by ``frame_seq`` only:
    a decided frame is remembered among the last RECENT, and a proposal for a frame up to RECENT
    before the last decided one is late and dropped. A proposal with a stray frame_seq (a
    message from outside the loop) is decided once and changes nothing else, since the loop's
    next frame is far from it; ``reset`` (a new world_sim, whose frames count from 0 again)
    forgets everything.
    """

    priority: tuple[str, ...]
    pending: dict[int, dict[str, tuple[int, bool, float]]] = field(default_factory=dict)
    decided: deque = field(default_factory=lambda: deque(maxlen=RECENT))
    _decided_set: set = field(default_factory=set)
    last: int | None = None  # the frame decided last

    def propose(self, behavior: str, frame_seq: int, action: int, active: bool,
                t: float) -> Decision | None:
        """Add a proposal; return the decision if this frame is now decided."""
        if behavior not in self.priority or frame_seq in self._decided_set:
            return None
        if self.last is not None and self.last - RECENT < frame_seq < self.last:
            return None  # late: a newer frame was decided already
        props = self.pending.setdefault(frame_seq, {})
        props[behavior] = (action, active, t)
        while len(self.pending) > PENDING:  # frames whose other proposals never came
            del self.pending[next(iter(self.pending))]
        for name in self.priority:
            if name not in props:
                return None
            act, is_active, _ = props[name]
            if is_active:
                return self._decide(frame_seq, act, name, t)
        return self._decide(frame_seq, STOP_ACTION, "none", t)

    def reset(self) -> None:
        """Forget every frame (the frames' source restarted)."""
        self.pending.clear()
        self.decided.clear()
        self._decided_set.clear()
        self.last = None

    def _decide(self, frame_seq: int, action: int, source: str, t: float) -> Decision:
        if len(self.decided) == self.decided.maxlen:
            self._decided_set.discard(self.decided[0])
        self.decided.append(frame_seq)
        self._decided_set.add(frame_seq)
        self.last = frame_seq
        self.pending.pop(frame_seq, None)
        for k in [k for k in self.pending if k < frame_seq - PENDING]:
            del self.pending[k]
        return Decision(frame_seq, action, source, t)
