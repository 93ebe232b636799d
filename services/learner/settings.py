"""The learner's settings and the mode dispatch; each mode's algorithm has its own module."""

from __future__ import annotations

from dataclasses import dataclass

from roboinfant.runtime.config import doc
from roboinfant.science.actions import CAMERA_WIDTH, TARGET_LARGE_PX, TARGET_SMALL_PX
from roboinfant.science.curriculum import NEAR_DISTANCE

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


@dataclass
class PursuitConfig:
    """Settings of pursuit learning (every one a flag of `roboinfant train pursuit`)."""

    gamma: float = doc("discount factor of eq. (6)", 0.9)
    alpha: float = doc("learning rate at the start", 0.5)
    alpha_min: float = doc("learning rate floor", 0.1)
    alpha_decay_steps: int = doc("steps over which alpha falls linearly to its floor",
                                 1_000_000)
    epsilon: float = doc("exploration rate at the start (epsilon-greedy)", 0.3)
    epsilon_min: float = doc("exploration floor", 0.05)
    epsilon_decay_steps: int = doc("steps over which epsilon falls linearly", 1_000_000)
    max_steps: int = doc("frames before an episode ends without contact", 300)
    frames_per_action: int = doc("frames each chosen action is held (one decision each)", 4)
    envs: int = doc("geometric worlds stepped together", 64)
    total_steps: int = doc("environment steps (frames) to train for", 2_000_000)
    lem: bool = doc("Learning from Easy Missions (else uniform random starts)", True)
    lem_levels: int = doc("LEM: number of start difficulty levels", 5)
    lem_advance: float = doc("LEM: success rate over the window that moves to the next level",
                             0.8)
    lem_window: int = doc("LEM: episodes in the success window", 100)
    eval_every: int = doc("steps between greedy evaluations on hard starts", 50_000)
    keep_best: bool = doc("return the Q table of the best greedy evaluation (else the last)",
                          True)
    eval_episodes: int = doc("episodes per greedy evaluation", 200)
    target_motion: str = doc("still or circle", "still")
    seed: int = doc("random seed", 0)
    width: int = doc("image width, px (for the position thirds)", CAMERA_WIDTH)
    size_small: float = doc("apparent diameter below which the target is small (far), px",
                            TARGET_SMALL_PX)
    size_large: float = doc("apparent diameter above which the target is large (near), px",
                            TARGET_LARGE_PX)
    move_px: float = doc("image x change counted as moving left/right, px", 2.0)
    grow_px: float = doc("size change counted as enlarging/shrinking, px", 3.0)
    noise_px: float = doc("training: tracker-like noise added to the geometric x and size, px",
                          1.0)
    task_distance: float = doc("the task: farthest start of the ball, m", 0.8)
    task_bearing: float = doc("the task: widest start bearing either side, rad", 0.5)
    in_view: bool = doc("starts only where the whole ball is in view (else the ball may start "
                        "out of view, and the lost states matter)", True)
    compiled: bool = doc("train and evaluate in compiled loops where the worlds allow it "
                         "(geometric, no obstacles): the same table and curve as the loops in "
                         "Python, bit for bit, 3-4 times sooner", True)
    stop_at: float = doc("stop training once greedy success reaches this (0: train the whole "
                         "budget)", 0.0)

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if not 0 < self.gamma < 1:
            raise ValueError("--gamma must be in (0, 1)")
        if not 0 < self.alpha_min <= self.alpha <= 1:
            raise ValueError("need 0 < --alpha-min <= --alpha <= 1")
        if not 0 <= self.epsilon_min <= self.epsilon <= 1:
            raise ValueError("need 0 <= --epsilon-min <= --epsilon <= 1")
        if self.frames_per_action < 1:
            raise ValueError("--frames-per-action must be >= 1")
        if self.seed < 0:
            raise ValueError("--seed must be >= 0")
        if self.envs < 1 or self.total_steps < 1 or self.max_steps < 1:
            raise ValueError("--envs, --total-steps and --max-steps must be >= 1")
        if self.task_distance < NEAR_DISTANCE or not 0.05 <= self.task_bearing <= 3.1:
            raise ValueError(f"--task-distance must be >= {NEAR_DISTANCE} m and --task-bearing "
                             "in [0.05, 3.1] rad")
        if self.target_motion not in ("still", "circle"):
            raise ValueError("--target-motion must be still or circle")


@dataclass
class YouthConfig:
    """The coordination's settings (``compose/youth.toml`` sets them for the bus)."""

    switch_px: float = doc("avoid when the obstacle candidate is at least this wide, px", 65.0)
    only_obstacle: bool = doc("avoid only when the target is not seen nearer than the obstacle",
                              False)
    latch: int = doc("decisions avoidance keeps control after the obstacle was last seen very "
                     "large", 2)
    max_steps: int = doc("frames before an episode ends without contact", 900)

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if not 0 < self.switch_px < float("inf") or self.max_steps < 1:
            raise ValueError("--switch-px and --max-steps must be positive")
