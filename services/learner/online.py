"""Pursuit on the bus (§4.2): the Q-table agent fed by the tracker's target observations.

Pure: observations in, actions and start requests out. Decisions are taken every
``frames_per_action`` frames of an episode; with ``learn`` it updates Q by eq. (6) online
(reward 1 on the contact event), else it acts greedily from a trained table.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from roboinfant.learner import pursuit
from roboinfant.learner.episodes import Decision, EpisodeEnd
from roboinfant.learner.pursuit import PursuitConfig
from roboinfant.science.actions import STOP_ACTION

STOP = STOP_ACTION


@dataclass
class PursuitAgent:
    """One robot's pursuit behaviour over episodes."""

    cfg: PursuitConfig
    q: np.ndarray
    learn: bool
    epsilon: float
    seed: int = 0
    rng: np.random.Generator = field(init=False)
    memory: pursuit.Tracker = field(init=False)
    start_frame: int | None = None  # first frame of the running episode, None: between
    last_frame: int = 0  # the running episode's latest observed frame
    contact_frame: int | None = None
    action: int = STOP
    last: tuple[int, int] | None = None  # (state, action) of the last decision
    values: np.ndarray = field(init=False)
    results: list[EpisodeEnd] = field(default_factory=list)

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        self.memory = pursuit.Tracker(1, self.cfg.width)
        self.values = np.zeros(pursuit.N_ACTIONS, np.float32)
        self.decided: Decision | None = None  # this frame's decision, if it took one

    def begin(self, frame_seq: int) -> None:
        """A new episode starts at ``frame_seq`` (the operator has pointed at the target)."""
        self.start_frame, self.contact_frame, self.last_frame = frame_seq, None, frame_seq
        self.memory.reset(np.array([0]))
        self.action, self.last = STOP, None

    def close(self) -> EpisodeEnd | None:
        """The world ended the running episode on its own (the parents started the next): a
        success, with its reward, if its contact came; else a timeout. None if none ran."""
        if self.start_frame is None:
            return None
        if self.contact_frame is not None:
            self._reward()
            return self._end(True, self.contact_frame - self.start_frame)[1]
        return self._end(False, self.last_frame - self.start_frame)[1]

    def _reward(self) -> None:
        """Eq. (6) for the last decision with the contact's reward 1, ending the episode."""
        if self.learn and self.last is not None:
            s, a = self.last
            pursuit.q_update(self.q, np.array([s]), np.array([a]), np.array([1.0]),
                             np.array([s]), np.array([True]), self.cfg.alpha_min,
                             self.cfg.gamma)

    def contact(self, frame_seq: int) -> None:
        """The contact event for ``frame_seq`` (the reward)."""
        if self.start_frame is not None and frame_seq >= self.start_frame:
            self.contact_frame = frame_seq

    def observe(self, frame_seq: int, found: bool, x: float, size: float
                ) -> tuple[int, EpisodeEnd | None]:
        """The action for this frame, and the episode's end if it ended now."""
        self.decided = None
        if self.start_frame is None or frame_seq < self.start_frame:
            return STOP, None
        k = frame_seq - self.start_frame
        self.last_frame = frame_seq
        if self.contact_frame is not None and frame_seq >= self.contact_frame:
            self._reward()  # the contact's reward ends the episode
            self.decided = Decision("pursuit", -1, self.last[1] if self.last else -1, 1.0, STOP)
            return self._end(True, k)
        if k >= self.cfg.max_steps:
            return self._end(False, k)
        if k % self.cfg.frames_per_action == 0:
            s = int(self.memory.state(self.cfg, np.array([found]), np.array([x]),
                                      np.array([size]))[0])
            if self.learn and self.last is not None:
                ps, pa = self.last
                pursuit.q_update(self.q, np.array([ps]), np.array([pa]), np.array([0.0]),
                                 np.array([s]), np.array([False]), self.cfg.alpha_min,
                                 self.cfg.gamma)
            explore = self.learn and self.rng.random() < self.epsilon
            self.action = (int(self.rng.integers(pursuit.N_ACTIONS)) if explore
                           else int(pursuit.greedy(self.q, np.array([s]),
                                                   self.rng if self.learn else None)[0]))
            self.memory.prev_action = np.array([self.action])
            self.values = self.q[s].astype(np.float32)
            self.last = (s, self.action)
            self.decided = Decision("pursuit", s, s % pursuit.N_ACTIONS, 0.0, self.action)
        return self.action, None

    def _end(self, success: bool, frames: int) -> tuple[int, EpisodeEnd]:
        end = EpisodeEnd(success, frames)
        self.results.append(end)
        self.start_frame, self.last, self.action = None, None, STOP
        return STOP, end
