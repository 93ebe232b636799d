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
    starts: str = doc("pursuit: evaluate on these episodes, 'seed,distance,bearing;...' (each "
                      "its own seeded world, the ball at distance m and bearing rad), then idle",
                      "")
    resets: str = doc("pursuit: who starts the next episode: learner (asks world_sim's "
                      "sim/reset for the parents' next start) or parents (world_sim runs them "
                      "on its own, --parents; the learner only follows)", "learner")
    rooms: str = doc("youth: evaluate on these rooms, their seeds 's1,s2,...', then idle", "")
    youth_rule: str = doc("youth: detour (the committed detour over the tracker's obstacle "
                          "memory) or paper (§5: avoid when the candidate's box is very wide)",
                          "detour")

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if self.mode not in MODES:
            raise ValueError(f"--mode must be one of {', '.join(MODES)}, not {self.mode!r}")
        if self.hold < 1:
            raise ValueError("--hold must be >= 1")
        if self.youth_rule not in ("detour", "paper"):
            raise ValueError(f"--youth-rule must be detour or paper, not {self.youth_rule!r}")
        if self.seed < 0:
            raise ValueError("--seed must be >= 0")
        if not 0 <= self.epsilon <= 1:
            raise ValueError("--epsilon must be in [0, 1]")
        if self.resets not in ("learner", "parents"):
            raise ValueError(f"--resets must be learner or parents, not {self.resets!r}")
        if self.starts and self.resets == "parents":
            raise ValueError("--starts asks for its own episodes: it needs --resets learner")
        if self.starts:
            parse_starts(self.starts)
        if self.rooms:
            parse_rooms(self.rooms)


def parse_starts(text: str) -> list[tuple[int, float, float]]:
    """``seed,distance,bearing;...`` -> [(seed, distance, bearing)]; ValueError naming the bad
    item."""
    out = []
    for item in filter(None, (p.strip() for p in text.split(";"))):
        parts = item.split(",")
        try:
            if len(parts) != 3:
                raise ValueError
            seed, d, b = int(parts[0]), float(parts[1]), float(parts[2])
        except ValueError:
            raise ValueError(f"--starts: {item!r} is not seed,distance,bearing") from None
        if seed < 0 or not (0 < d < 100 and -3.2 < b < 3.2):
            raise ValueError(f"--starts: {item!r} is out of range")
        out.append((seed, d, b))
    if not out:
        raise ValueError("--starts: no episodes given")
    return out


def format_starts(starts: list[tuple[int, float, float]]) -> str:
    """The ``--starts`` text of [(seed, distance, bearing)] (floats exactly, as repr)."""
    return ";".join(f"{s},{d!r},{b!r}" for s, d, b in starts)


def parse_rooms(text: str) -> list[int]:
    """``s1,s2,...`` -> room seeds; ValueError naming the bad item."""
    out = []
    for item in filter(None, (p.strip() for p in text.split(","))):
        try:
            seed = int(item)
        except ValueError:
            raise ValueError(f"--rooms: {item!r} is not a room seed") from None
        if seed < 0:
            raise ValueError(f"--rooms: {item!r} is negative")
        out.append(seed)
    if not out:
        raise ValueError("--rooms: no rooms given")
    return out
