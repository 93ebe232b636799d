"""world_sim's settings (its CLI flags)."""

from __future__ import annotations

from dataclasses import dataclass

from roboinfant.messages.topics import SERVICES
from roboinfant.runtime.config import doc


@dataclass
class WorldSimConfig:
    """world_sim service settings."""

    env: str = doc("environment preset or file", "empty")
    seed: int = doc("random seed (sensor noise, start choices)", 0)
    clock: str = doc("lockstep (wait for each frame's wheel command) or realtime", "lockstep")
    rate: float = doc("frames per second (the sim step is 1/rate)", 30.0)
    lockstep_timeout: float = doc("lockstep: seconds to wait for a wheel command before holding "
                                  "the last one and stepping, when a service it awaited is not "
                                  "alive", 0.5)
    lockstep_patience: float = doc("lockstep: seconds to wait for a wheel command while every "
                                   "awaited service is alive (a slow service is waited for, not "
                                   "overtaken), before holding the last one", 10.0)
    wait_for: tuple[str, ...] = doc("services whose liveliness to await before frame 0 (both "
                                    "clocks)",
                                    tuple(s for s in SERVICES if s != "world_sim"))
    max_frames: int = doc("stop stepping after this many frames (0: never)", 0)
    parents: str = doc("the parents run the curriculum on their own (§4.1): lem (easy starts "
                       "first) or whole (the whole task); they end each episode at contact or "
                       "after --episode-frames and start the next, with no reset request. Empty: "
                       "episodes change only on sim/reset", "")
    episode_frames: int = doc("--parents: frames before an episode without contact ends", 300)

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if self.clock not in ("lockstep", "realtime"):
            raise ValueError(f"--clock must be lockstep or realtime, not {self.clock!r}")
        if not 1 <= self.rate <= 1000:
            raise ValueError("--rate must be in 1..1000 frames per second")
        if not 0 < self.lockstep_timeout <= self.lockstep_patience:
            raise ValueError("need 0 < --lockstep-timeout <= --lockstep-patience")
        if self.max_frames < 0:
            raise ValueError("--max-frames must be >= 0")
        if self.seed < 0:
            raise ValueError("--seed must be >= 0")
        if self.parents not in ("", "lem", "whole"):
            raise ValueError(f"--parents must be lem or whole, not {self.parents!r}")
        if self.episode_frames < 1:
            raise ValueError("--episode-frames must be >= 1")
