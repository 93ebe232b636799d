"""The order of an episode's first inputs: the operator's event before what the tracker saw.

world_sim sends the operator's pointing (``sim/event``, kind ``operator``) for an episode's
first frame before the frame itself, but a behaviour hears it on one link and the tracker's
observation of that frame on another: on a busy machine the observation can come first. A
behaviour that handled it first would act as if no episode were running (a stop where its
policy would move), and the bus would no longer give the run that one process gives. The gate
holds what the tracker saw in an episode whose operator event has not been heard yet, and
hands it on once it has; if the event never comes (a learner started mid-episode), after
``wait`` seconds, as it is.
"""

from __future__ import annotations

from typing import Any


class EpisodeGate:
    """Inputs tagged with their frame's episode, held until that episode's operator event."""

    def __init__(self, wait: float = 0.2) -> None:
        self.wait = wait
        self.episode = -1  # the last episode whose operator event was heard (or given up on)
        self._held: list[tuple[float, int, Any]] = []  # (since, episode, input), in order

    def admit(self, episode: int, item: Any, now: float) -> bool:
        """True: handle ``item`` now. False: it is held (its episode's operator event has not
        come, or an earlier input is held: order is kept). ``episode`` -1: not tagged."""
        if self._held or (episode >= 0 and episode > self.episode):
            self._held.append((now, episode, item))
            return False
        return True

    def opened(self, episode: int) -> list[Any]:
        """The operator event of ``episode`` came: the held inputs to handle now, in order."""
        self.episode = max(self.episode, episode)
        return self._release(lambda ep: ep <= self.episode)

    def expired(self, now: float) -> list[Any]:
        """The held inputs to handle now because the first has waited ``wait`` s (the event it
        waits for is not coming: its episode counts as heard)."""
        if not self._held or now - self._held[0][0] < self.wait:
            return []
        self.episode = max(self.episode, self._held[0][1])
        return self._release(lambda ep: ep <= self.episode)

    def _release(self, ready) -> list[Any]:
        out = []
        while self._held and ready(self._held[0][1]):
            out.append(self._held.pop(0)[2])
        return out
