"""The learner's episodes without I/O: which are its own (an evaluation's list, asked for one
by one, or every one), what to ask sim/reset for next, and what an observation's pointing
means for the running one. Both learner nodes run it; the reset requests go out from them."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from roboinfant.learner.episodes import reset_request
from roboinfant.messages import msgs
from roboinfant.messages.episodes import EpisodeWatch

BEGIN, ASK_FIRST, ASK_MIDWAY = "begin", "ask first", "ask midway"


class Plan:
    """``todo``: the evaluation's episodes (None: every episode is ours); ``ask(item)``: the
    request for one of them; ``free()``: the request after an episode when there is no list
    (None: the world starts the next on its own)."""

    def __init__(self, env: str, todo: list[Any] | None,
                 ask: Callable[[Any], msgs.ResetRequest],
                 free: Callable[[], msgs.ResetRequest | None], ask_midway: bool = True) -> None:
        self.env, self.todo, self.ask, self.free = env, todo, ask, free
        self.ours = todo is None  # the running episode is one the learner counts
        self.current: Any = None  # the item of the episode asked for last
        self.episodes = EpisodeWatch()  # the frames' episodes, as the tracker reads them
        self.asked_midway = False
        self.ask_midway = ask_midway

    def next(self) -> msgs.ResetRequest | None:
        """The request for the next episode: the list's next, or the end of the last one
        (then idle), or ``free()``'s."""
        if self.todo:
            self.current = self.todo.pop(0)
            self.ours = True
            return self.ask(self.current)
        if self.todo is not None:  # all asked for: end the last one, then idle
            self.ours = False
            return reset_request(self.env)
        return self.free()

    def on_frame(self, episode: int, pointed: bool, running: bool) -> str | None:
        """What a frame of ``episode`` means: BEGIN (the operator pointed: one of ours starts),
        ASK_FIRST (world_sim's own first episode: ask for the first of ours), ASK_MIDWAY
        (started within an episode, a restart: no pointing will come, so ask for the next
        rather than idle), or None. ``running``: the agent has an episode running."""
        self.episodes.see(episode, pointed)
        if pointed:
            if self.ours:
                return BEGIN
            return ASK_FIRST if self.todo else None
        if (self.episodes.midway and not running and not self.asked_midway
                and self.ask_midway):
            self.asked_midway = True
            return ASK_MIDWAY
        return None
