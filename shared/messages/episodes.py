"""Where a reader of the frames stands in the world's episodes: the one reading of a frame's
``episode`` number and ``pointed`` flag that the tracker and the learner share (world_sim, or
the camera, numbers the episodes; the operator points at the target on an episode's first
frame). Pure: no I/O."""

from __future__ import annotations


class EpisodeWatch:
    """``see(episode, pointed)`` for each frame, in order: whether it begins an episode (its
    number differs from the last frame's; a restarted world counts from 0 again); ``pointed``:
    the operator's pointing came in this episode (a reader started within an episode never
    hears it); ``midway``: this episode began before the reader heard its pointing."""

    def __init__(self) -> None:
        self.episode = -1  # the latest frame's episode
        self.heard = -1  # the latest episode whose pointing came

    def see(self, episode: int, pointed: bool) -> bool:
        """Read one frame's episode fields; True when it begins an episode."""
        begins = episode != self.episode
        self.episode = episode
        if pointed:
            self.heard = episode
        return begins

    @property
    def pointed(self) -> bool:
        """The operator has pointed in the running episode."""
        return self.episode >= 0 and self.heard == self.episode

    @property
    def midway(self) -> bool:
        """The running episode's pointing was never heard (the reader started within it)."""
        return self.episode >= 0 and self.heard != self.episode
