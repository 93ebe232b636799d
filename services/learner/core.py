"""The learner's settings and the mode dispatch; each mode's algorithm has its own module."""

from __future__ import annotations

from dataclasses import dataclass

from roboinfant.config import doc

MODES = ("babble",)


@dataclass
class LearnerConfig:
    """Learner service settings."""

    mode: str = doc("what the learner does: babble (random wandering)", "babble")
    hold: int = doc("babble: frames each random action is held", 15)
    seed: int = doc("random seed", 0)

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if self.mode not in MODES:
            raise ValueError(f"--mode must be one of {', '.join(MODES)}, not {self.mode!r}")
        if self.hold < 1:
            raise ValueError("--hold must be >= 1")
