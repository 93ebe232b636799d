"""The learner's settings and the mode dispatch; each mode's algorithm has its own module."""

from __future__ import annotations

from dataclasses import dataclass

from roboinfant.config import doc

MODES = ("babble", "pursuit", "youth")


@dataclass
class LearnerConfig:
    """Learner service settings."""

    mode: str = doc("babble (random wandering), pursuit (Q-learned target pursuit) or youth "
                    "(pursuit and avoidance by subsumption)", "babble")
    hold: int = doc("babble: frames each random action is held", 15)
    seed: int = doc("random seed", 0)
    policy: str = doc("pursuit: a trained Q table (roboinfant train pursuit); empty: learn "
                      "from scratch online", "")
    learn: bool = doc("pursuit: update Q online by eq. (6) (default: only without --policy)",
                      False)
    epsilon: float = doc("pursuit: exploration rate when learning online", 0.1)
    lem: bool = doc("pursuit: easy starts first (LEM), else the whole task", False)
    env: str = doc("pursuit: environment asked for at each reset", "target")
    save: str = doc("pursuit: write the Q table here when stopping", "")
    switch_px: float = doc("youth: avoid when the obstacle candidate is at least this wide, px "
                           "(0: the policy file's)", 0.0)

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if self.mode not in MODES:
            raise ValueError(f"--mode must be one of {', '.join(MODES)}, not {self.mode!r}")
        if self.hold < 1:
            raise ValueError("--hold must be >= 1")
        if not 0 <= self.epsilon <= 1:
            raise ValueError("--epsilon must be in [0, 1]")
