"""The detour learned as the paper learns its behaviours (§4.2, §5): Q-learning over a state that
includes the obstacle memory, in youth rooms the parents grade as LEM grades its starts.

The switch and the obstacle gone round are the designed detour's (``detour.Detour``): avoidance
takes control when a remembered obstacle is in the way to the ball's floor point. While it has
control the action is argmax_a Q(s, a) over the forward actions (``forward_actions``), where s
is the memory state: the committed obstacle's bearing, its gap beyond the clearance circle, and
the ball's remembered bearing, an action kept while that state stays the same. What the
designed detour knows vetoes the table: an action whose predicted path (babyhood's motion)
touches a remembered obstacle is not chosen, and where every forward action would, the designed
detour's own action is taken (and nothing is learned from it). Learning is SMDP
Q-learning between avoidance's choices: decisions in between count as time (discounted), each
choice costs ``step_cost`` (going round should end), and the episode's end pays +1 for a clean
contact and -1 for a collision (the parents stop the robot there) or for running out of time.
Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from roboinfant.learner.detour import Detour
from roboinfant.runtime.config import doc
from roboinfant.science.actions import N_ACTIONS

BEARING_EDGES = np.array([-1.6, -0.9, -0.4, 0.0, 0.4, 0.9, 1.6])  # rad: 8 bins of the obstacle
GAP_EDGES = np.array([0.0, 0.4, 1.0, 2.0])  # camera heights beyond clearance: 5 bins
TARGET_EDGES = np.array([-0.8, -0.3, 0.3, 0.8])  # rad: 5 bins of the ball, and "not placed"
N_BEARING, N_GAP, N_TARGET = len(BEARING_EDGES) + 1, len(GAP_EDGES) + 1, len(TARGET_EDGES) + 2
N_STATES = N_BEARING * N_GAP * N_TARGET


def forward_actions(geometry) -> np.ndarray:
    """The actions the learned detour chooses among: those babyhood's motion says carry the
    robot forward (a step at least a quarter of the fastest); going round never needs
    backing away, and standing still only dithers."""
    tau = np.asarray(geometry.tau, float)
    return np.flatnonzero(tau >= 0.25 * tau.max())


def state(around: np.ndarray, clear: float, target: np.ndarray | None) -> int:
    """The memory state of a detour decision: the committed obstacle's bearing and gap beyond
    its clearance circle (robot frame, camera heights), the ball's bearing or "not placed"."""
    b = int(np.searchsorted(BEARING_EDGES, np.arctan2(around[1], around[0])))
    g = int(np.searchsorted(GAP_EDGES, np.hypot(*around) - clear))
    t = (N_TARGET - 1 if target is None
         else int(np.searchsorted(TARGET_EDGES, np.arctan2(target[1], target[0]))))
    return (b * N_GAP + g) * N_TARGET + t


@dataclass(frozen=True)
class DetourLearningConfig:
    """Q-learning of the detour in graded youth rooms."""

    episodes: int = doc("training episodes in all", 4000)
    envs: int = doc("rooms run side by side (one batch; the parents grade per batch)", 100)
    alpha: float = doc("learning rate", 0.2)
    gamma: float = doc("discount per decision (a room runs out within its reach)", 0.99)
    step_cost: float = doc("cost of each decision avoidance takes (a detour should end)", 0.0)
    shaping: float = doc("potential-based shaping: the ball's remembered distance, camera "
                         "heights, times this (0: the contact and collision alone)", 0.0)
    epsilon: float = doc("exploration at the start (falls linearly to a tenth of it)", 0.15)
    promote: float = doc("a batch's clean success at which the parents make the rooms harder",
                         0.7)
    episode_frames: int = doc("frames before a training room ends without contact (a room "
                              "run out counts as a failure; shorter than evaluation's, so that "
                              "loitering costs within the discount's reach)", 480)
    seed: int = doc("random seed (rooms, exploration)", 0)

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if self.episodes < 1 or self.envs < 1 or self.episode_frames < 1:
            raise ValueError("--episodes, --envs and episode_frames must be >= 1")
        if not (0 < self.alpha <= 1 and 0 < self.gamma <= 1 and 0 <= self.epsilon <= 1
                and 0 < self.promote <= 1):
            raise ValueError("need 0 < alpha, gamma, promote <= 1 and 0 <= epsilon <= 1")


@dataclass
class LearnedDetour(Detour):
    """The detour whose action while going round is the Q table's (greedy, or
    epsilon-greedy when learning), chosen when the memory state changes (or after ``hold``
    decisions in one): a coarse state seen again and again would teach each action the value
    of the state itself. ``chose`` is this decision's (state, action, the ball's remembered
    distance) when it chose anew."""

    q: np.ndarray = field(default_factory=lambda: np.zeros((N_STATES, N_ACTIONS)))
    epsilon: float = 0.0
    rng: np.random.Generator | None = None
    hold: int = 8  # decisions an action is kept while the memory state stays the same

    def __post_init__(self) -> None:
        self.allowed = forward_actions(self.geometry)
        super().__post_init__()

    def reset(self) -> None:
        """A new episode."""
        super().reset()
        self.chose: tuple[int, int, float] | None = None
        self._held: tuple[int, int, int] | None = None  # (state, action, decisions held)

    def decide(self, memory: np.ndarray, motion: np.ndarray, target_found: bool,
               target_x: float, target_y: float, target_size: float, pursuit_action: int
               ) -> tuple[int, bool]:
        """As ``Detour.decide``; the action while active comes from the Q table."""
        self.chose, self._chase = None, pursuit_action
        return super().decide(memory, motion, target_found, target_x, target_y, target_size,
                              pursuit_action)

    def act(self, around: np.ndarray, clear: float, pred: np.ndarray, gap: np.ndarray) -> int:
        """argmax_a Q(s, a) over the forward actions whose predicted path touches no remembered
        obstacle, for the memory state s (ties by the action order; in a state never learned,
        pursuit's action where it touches none, else the first that does not), or a random one
        of them with probability ``epsilon``; the designed detour's action where every forward
        action touches."""
        s = state(around, clear, self.target)
        # the veto: what the designed detour knows, each action's predicted touch (its path
        # under babyhood's motion nearer a remembered obstacle than ``touch``), refuses it
        safe = self.allowed[~self.touching(gap)[self.allowed]]
        if not len(safe):  # every forward action touches: the designed detour's way out
            self._held = None
            return super().act(around, clear, pred, gap)
        if (self._held is not None and self._held[0] == s and self._held[2] < self.hold
                and self._held[1] in safe):
            self._held = (s, self._held[1], self._held[2] + 1)  # the same state: keep on
            return self._held[1]
        if self.rng is not None and self.rng.random() < self.epsilon:
            a = int(self.rng.choice(safe))
        elif not self.q[s, safe].any():
            a = int(self._chase) if self._chase in safe else int(safe[0])
        else:
            a = int(safe[np.argmax(self.q[s, safe])])
        far = 0.0 if self.target is None else float(np.hypot(*self.target))
        self.chose = (s, a, far)
        self._held = (s, a, 1)
        return a


@dataclass
class SmdpLearner:
    """Q-learning between one robot's avoidance decisions (pursuit's in between are time)."""

    q: np.ndarray
    alpha: float
    gamma: float
    step_cost: float = 0.0
    shaping: float = 0.0
    allowed: np.ndarray | None = None  # the actions chosen among (None: all)
    pending: dict = field(default_factory=dict)  # robot -> (state, action, distance, decision)

    def decided(self, i: int, t: int, chose: tuple[int, int, float] | None) -> None:
        """Robot ``i``'s decision ``t``: if avoidance acted (state, action, the ball's
        remembered distance), the last pending choice learns from this state's value and this
        one waits for its own outcome."""
        if chose is None:
            return
        s2, a2, far2 = chose
        if i in self.pending:
            s, a, far, t0 = self.pending[i]
            g = self.gamma ** (t - t0)
            # potential-based shaping, phi = -shaping * the ball's distance (policy-invariant)
            shaped = self.shaping * (far - g * far2)
            best = self.q[s2].max() if self.allowed is None else self.q[s2, self.allowed].max()
            self._update(s, a, -self.step_cost + shaped + g * best)
        self.pending[i] = (s2, a2, far2, t)

    def ended(self, i: int, t: int, reward: float) -> None:
        """Robot ``i``'s episode ended at decision ``t`` with ``reward``."""
        if i in self.pending:
            s, a, far, t0 = self.pending.pop(i)
            self._update(s, a, -self.step_cost + self.shaping * far
                         + self.gamma ** max(t - t0 - 1, 0) * reward)

    def _update(self, s: int, a: int, target: float) -> None:
        self.q[s, a] += self.alpha * (target - self.q[s, a])
