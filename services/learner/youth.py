"""Youth (§5): target pursuit and obstacle avoidance coordinated by subsumption.

Each decision (every ``frames_per_action`` frames) both behaviours look at their own routine's
observation: pursuit at the target (its 2300-state Q table, §4.2), avoidance at the largest
obstacle candidate (the obstacle-tracking Q table and its derived avoidance actions, §4.3(b)).
The switching condition: pursue, unless the obstacle is observed very large (its candidate box
at least ``switch_px`` wide); then avoidance subsumes pursuit. Pure numpy; the same code runs in
the geometric world, through pixels, and (one robot at a time) in the learner service.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from roboinfant.learner import avoid, pursuit
from roboinfant.learner.detour import Detour, DetourConfig
from roboinfant.learner.detour_learning import N_STATES as DETOUR_STATES
from roboinfant.learner.detour_learning import LearnedDetour, SmdpLearner
from roboinfant.learner.episodes import Decision, EpisodeEnd
from roboinfant.learner.settings import PursuitConfig, YouthConfig  # noqa: F401 (their home)
from roboinfant.messages import npzfile
from roboinfant.science import egomotion
from roboinfant.science.actions import N_ACTIONS, STOP_ACTION
from roboinfant.science.actions import index as action_index
from roboinfant.science.egomotion import FloorGeometry

SOURCES = ("pursuit", "avoid")
# The hand-made reference of ``run``'s mode ``reference`` (not the paper's): over the same
# observations, arc away from the side of an obstacle candidate at least REF_SWITCH_PX wide and
# keep that turn for REF_HOLD decisions after it was last seen so; pursue otherwise.
REF_SWITCH_PX, REF_HOLD = 35.0, 6
REF_ARC_RIGHT, REF_ARC_LEFT = action_index(3, 0), action_index(0, 3)  # (right, left) levels


@dataclass
class YouthPolicy:
    """Both behaviours' tables and the switching condition."""

    q_pursuit: np.ndarray  # (2300, 25)
    pursuit_cfg: PursuitConfig
    q_track: np.ndarray  # (2300, 25) obstacle tracking
    track_cfg: PursuitConfig
    labels: np.ndarray  # (25,) action categories
    coeffs: np.ndarray  # (25, 2) babyhood's (a1, a2)
    avoid: np.ndarray  # (2300,) avoidance action per obstacle state
    cfg: YouthConfig
    visits: np.ndarray | None = None  # (2300, 25) obstacle tracking's updates per Q(s, a)
    geometry: FloorGeometry | None = None  # babyhood's floor geometry: the detour's
    detour_q: np.ndarray | None = None  # (DETOUR_STATES, 25) the learned detour's Q table

    @classmethod
    def build(cls, q_pursuit: np.ndarray, pursuit_cfg: PursuitConfig, q_track: np.ndarray,
              track_cfg: PursuitConfig, coeffs: np.ndarray, cfg: YouthConfig,
              visits: np.ndarray | None = None, geometry: FloorGeometry | None = None
              ) -> YouthPolicy:
        """Derive the avoidance behaviour from obstacle tracking (its values, and with
        ``visits`` only the learned ones) and babyhood's coefficients; ``geometry``, the floor
        geometry babyhood's pmvfs imply, is what the committed detour steers by."""
        labels = avoid.categories(coeffs)
        return cls(q_pursuit, pursuit_cfg, q_track, track_cfg, labels, coeffs[:, :2],
                   avoid.avoid_table(q_track, labels, coeffs, visits), cfg, visits, geometry)

    def switch(self, target_found: np.ndarray, target_size: np.ndarray,
               obstacle_found: np.ndarray, obstacle_size: np.ndarray) -> np.ndarray:
        """The switching condition (§5): True where avoidance subsumes pursuit."""
        very_large = obstacle_found & (obstacle_size >= self.cfg.switch_px)
        if self.cfg.only_obstacle:
            very_large &= ~(target_found & (target_size > 0.6 * obstacle_size))
        return very_large

    def relatch(self, latched, now):
        """Decisions avoidance still keeps control for: ``latch`` more after the obstacle was
        last seen very large (``now``); ints or arrays."""
        return np.where(now, self.cfg.latch + 1, np.maximum(latched - 1, 0))

    def decide(self, s_pursuit: np.ndarray, s_obstacle: np.ndarray, active: np.ndarray
               ) -> np.ndarray:
        """Actions: avoidance where ``active``, else the greedy pursuit action (ties broken
        by the state's fixed order, as on the bus)."""
        chase = pursuit.greedy(self.q_pursuit, s_pursuit, None)
        return np.where(active, self.avoid[s_obstacle], chase)


def save(path: str, policy: YouthPolicy) -> None:
    """Write a youth policy file (both tables, their settings, the categories, and the
    tracking visits when known)."""
    extra = {} if policy.visits is None else {"visits": policy.visits}
    if policy.geometry is not None:
        extra["floor"] = egomotion.pack(policy.geometry)
    if policy.detour_q is not None:
        extra["detour_q"] = policy.detour_q
    np.savez(path, **extra, q_pursuit=policy.q_pursuit, q_track=policy.q_track,
             coeffs=policy.coeffs, labels=policy.labels, avoid=policy.avoid,
             pursuit_config=json.dumps(dataclasses.asdict(policy.pursuit_cfg)),
             track_config=json.dumps(dataclasses.asdict(policy.track_cfg)),
             youth_config=json.dumps(dataclasses.asdict(policy.cfg)))


def load(path: str, cfg: YouthConfig | None = None) -> YouthPolicy:
    """Read a youth policy file; ValueError naming the file on anything wrong. ``cfg``
    replaces the file's switching settings."""
    if not os.path.isfile(path):
        raise ValueError(f"{path}: no such youth policy file")
    what = "youth policy"
    z = npzfile.read_arrays(path, ("q_pursuit", "q_track", "coeffs", "labels", "avoid",
                                   "pursuit_config", "track_config", "youth_config"), what,
                            optional=("visits", "floor", "detour_q"),
                            texts=("pursuit_config", "track_config", "youth_config"))
    parts = {k: z[k] for k in ("q_pursuit", "q_track", "coeffs", "labels", "avoid")}
    visits = z.get("visits")
    pcfg = npzfile.settings(PursuitConfig, z["pursuit_config"], path, what, "pursuit_config")
    tcfg = npzfile.settings(PursuitConfig, z["track_config"], path, what, "track_config")
    ycfg = cfg or npzfile.settings(YouthConfig, z["youth_config"], path, what, "youth_config")
    for name in ("q_pursuit", "q_track"):
        if parts[name].shape != (pursuit.N_STATES, N_ACTIONS) or not np.isfinite(
                parts[name]).all():
            raise ValueError(f"{path}: {name} of shape {parts[name].shape}, wants (2300, 25)")
    if (parts["avoid"].shape != (pursuit.N_STATES,) or parts["labels"].shape != (N_ACTIONS,)
            or parts["avoid"].dtype.kind not in "iu"
            or not ((0 <= parts["avoid"]) & (parts["avoid"] < N_ACTIONS)).all()):
        raise ValueError(f"{path}: bad avoidance table or categories")
    if parts["coeffs"].shape != (N_ACTIONS, 2) or not np.isfinite(parts["coeffs"]).all():
        raise ValueError(f"{path}: coeffs of shape {parts['coeffs'].shape}, wants (25, 2) "
                         "finite")
    if visits is not None and (visits.shape != (pursuit.N_STATES, N_ACTIONS)
                               or not (visits >= 0).all()):
        raise ValueError(f"{path}: visits of shape {visits.shape}, wants (2300, 25) counts "
                         ">= 0")
    detour_q = z.get("detour_q")
    if detour_q is not None and (detour_q.shape != (DETOUR_STATES, N_ACTIONS)
                                 or not np.isfinite(detour_q).all()):
        raise ValueError(f"{path}: detour_q of shape {detour_q.shape}, wants "
                         f"({DETOUR_STATES}, 25) finite")
    floor = z.get("floor")
    try:
        geometry = None if floor is None else egomotion.unpack(floor)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    return YouthPolicy(parts["q_pursuit"], pcfg, parts["q_track"], tcfg, parts["labels"],
                       parts["coeffs"], parts["avoid"], ycfg, visits, geometry, detour_q)


@dataclass
class Outcome:
    """Per episode: contact with the ball, any collision, frames, and who acted how often.
    A success, as a user counts one, is a contact in an episode with no collision at all."""

    contact: np.ndarray
    collided: np.ndarray
    steps: np.ndarray
    avoid_share: float
    paths: list  # per episode, the (x, y) of the robot at each decision (top views)
    excursion: np.ndarray | None = None  # per episode, the farthest the robot got from its start
    active: list | None = None  # per episode, whether avoidance had control at each decision
    remembered: list | None = None  # per episode, (x, y, radius) of each remembered obstacle at
    # each decision, put on the room's floor by the true pose (for figures only)
    actions: list | None = None  # per episode, the action applied at each of its frames

    @property
    def success(self) -> np.ndarray:
        """Contact and no collision in the episode."""
        return self.contact & ~self.collided

    def median_frames(self) -> float:
        """Median frames to a success (NaN with none)."""
        ok = self.success
        return float(np.median(self.steps[ok])) if ok.any() else float("nan")


def run(world, policy: YouthPolicy | None, mode: str, max_steps: int, seed: int,
        detour: DetourConfig | None = None, learner: SmdpLearner | None = None,
        epsilon: float = 0.0, progress: Callable[[int], None] | None = None) -> Outcome:
    """Run one episode per world in parallel until contact or ``max_steps``: ``mode`` is
    ``youth`` (the coordinated robot: pursuit, and the committed detour over the obstacle memory
    when an obstacle is in the way), ``learned`` (the same switch, the detour's actions from
    its learned Q table: ``policy.detour_q``, or ``learner``'s, which then learns from each
    decision, exploring with ``epsilon``, the episode ending at a collision), ``paper`` (§5's
    rule: avoidance from §4.3(b)'s clusters when the obstacle's box is very large),
    ``pursuit`` (pursuit alone), ``avoid`` (§4.3(b)'s avoidance whenever an obstacle is seen,
    Fig. 12(b)), ``random``, or ``reference`` (a hand-made turn away over the same boxes, see
    REF_SWITCH_PX). The worlds are placed already (the geometric world's or the pixel
    pipeline's ``place``); ``youth`` and ``learned`` need worlds that remember (``memory``,
    ``motion`` and ``geometry``). ``progress`` hears the frames each decision settled (stepped,
    or left over by an episode that ended): n * max_steps in all."""
    n = world.n
    pcfg = policy.pursuit_cfg if policy is not None else PursuitConfig()
    tcfg = policy.track_cfg if policy is not None else avoid.tracking_config()
    trk_p, trk_o = pursuit.Tracker(n, pcfg.width), pursuit.Tracker(n, tcfg.width)
    rng = np.random.default_rng(seed)
    contact, collided = np.zeros(n, bool), np.zeros(n, bool)
    steps, done = np.zeros(n, int), np.zeros(n, bool)
    avoided = decisions = 0
    latched = np.zeros(n, int)
    side = np.zeros(n, int)  # reference: +1 turn right (obstacle on the left), -1 turn left
    paths: list = [[] for _ in range(n)]
    held: list = [[] for _ in range(n)]
    marks: list = [[] for _ in range(n)]
    taken: list = [[] for _ in range(n)]
    unit = _metres_per_height(world)
    far = np.zeros(n)
    dcfg = detour or DetourConfig()
    detours: list[Detour] = []
    # the detour reads the policy's geometry, as the youth service does (with the bumper's
    # reach childhood learned); the world's where the policy holds none
    geometry = getattr(policy, "geometry", None) or getattr(world, "geometry", None)
    if mode == "youth":
        detours = [Detour(dcfg, geometry) for _ in range(n)]
    elif mode == "learned":
        q = learner.q if learner is not None else policy.detour_q
        if q is None:
            raise ValueError("the youth policy holds no learned detour (train it with "
                             "`roboinfant train detour`)")
        detours = [LearnedDetour(dcfg, geometry, q=q, epsilon=epsilon, rng=rng)
                   for _ in range(n)]
    t = 0
    while not done.all():
        ot, oo = world.observe(), world.observe_obstacle()
        s_p = trk_p.state(pcfg, ot.found, ot.x, ot.size)
        s_o = trk_o.state(tcfg, oo.found, oo.x, oo.size)
        if mode == "random":
            a = rng.integers(0, N_ACTIONS, n)
        elif mode == "reference":
            big = oo.found & (oo.size >= REF_SWITCH_PX)
            side = np.where(big, np.where(oo.x < pcfg.width / 2, 1, -1), side)
            latched = np.where(big, REF_HOLD, np.maximum(latched - 1, 0))
            arc = np.where(side > 0, REF_ARC_RIGHT, REF_ARC_LEFT)
            a = np.where(latched > 0, arc, pursuit.greedy(policy.q_pursuit, s_p, None))
            avoided += int(((latched > 0) & ~done).sum())
        elif mode in ("youth", "learned"):
            chase = pursuit.greedy(policy.q_pursuit, s_p, None)
            a, active = chase.copy(), np.zeros(n, bool)
            for i in np.flatnonzero(~done):
                a[i], active[i] = detours[i].decide(
                    world.memory(i), world.motion(i), bool(ot.found[i]), float(ot.x[i]),
                    float(ot.y[i]), float(ot.size[i]), int(chase[i]))
            avoided += int((active & ~done).sum())
        else:
            now = (policy.switch(ot.found, ot.size, oo.found, oo.size) if mode == "paper"
                   else oo.found if mode == "avoid" else np.zeros(n, bool))
            latched = policy.relatch(latched, now)
            active = latched > 0
            a = policy.decide(s_p, s_o, active)
            avoided += int((active & ~done).sum())
        decisions += int((~done).sum())
        on = active if mode in ("youth", "learned", "paper", "avoid") else np.zeros(n, bool)
        if learner is not None:
            for i in np.flatnonzero(~done):
                learner.decided(int(i), t, detours[i].chose)
        for i in np.flatnonzero(~done):
            xy = tuple(world.pose_of(i)[:2])
            paths[i].append(xy)
            held[i].append(bool(on[i]))
            if detours and unit is not None:
                x, y, th = world.pose_of(i)
                c, s_ = np.cos(th), np.sin(th)
                for mx, my, mr, _ in world.memory(i):
                    marks[i].append((x + unit * (c * mx - s_ * my), y + unit * (s_ * mx + c * my),
                                     unit * mr))
            far[i] = max(far[i], float(np.hypot(xy[0] - paths[i][0][0], xy[1] - paths[i][0][1])))
        stepped = 0
        for _ in range(pcfg.frames_per_action):  # an episode is at most max_steps frames
            live = ~done & ~contact & (steps < max_steps)
            stepped += int(live.sum())
            for i in np.flatnonzero(live):
                taken[i].append(int(a[i]))
            onset = world.step(np.where(live, a, STOP_ACTION))
            collided |= onset & live
            steps += live
            contact |= world.touching() & live
        for i, d in enumerate(detours):
            d.moved(int(a[i]), pcfg.frames_per_action)
        trk_p.prev_action = a
        trk_o.prev_action = a
        ended = (contact | (steps >= max_steps) | (collided & (learner is not None))) & ~done
        if learner is not None:
            for i in np.flatnonzero(ended):
                learner.ended(int(i), t, 1.0 if contact[i] and not collided[i] else -1.0)
        done |= ended
        if progress is not None:
            progress(stepped + int((max_steps - steps[ended]).sum()))
        t += 1
    return Outcome(contact, collided, steps, avoided / max(decisions, 1), paths, far, held,
                   marks if detours else None, taken)


def digest(actions: list[int]) -> str:
    """A short fingerprint of an episode's action sequence (equal runs, equal digests)."""
    return hashlib.sha1(bytes(int(a) for a in actions)).hexdigest()[:12]


def _metres_per_height(world) -> float | None:
    """The true camera height of a world, to draw the memory on the room (figures only)."""
    cam = getattr(world, "camera", None)
    if cam is None and hasattr(world, "worlds"):
        cam = world.worlds[0].camera
    return None if cam is None else float(cam.height_m)


def evaluate(make_world: Callable[[list[int]], object], policy: YouthPolicy, seeds: list[int],
             max_steps: int, seed: int = 0, reference: bool = False,
             skip_youth: bool = False, baseline: bool = True,
             progress: Callable[[int], None] | None = None, learned: bool = True
             ) -> dict[str, Outcome]:
    """The coordinated robot (unless ``skip_youth``: measured elsewhere), and beside it the
    learned detour (when the policy holds one), the paper's rule, pursuit alone and a random
    policy (unless not ``baseline``: a comparison of the robot alone, as with the bus), and, if
    asked, the hand-made reference, on the same seeded rooms."""
    return {mode: run(make_world(seeds), policy, mode, max_steps, seed, progress=progress)
            for mode in modes_of(policy, skip_youth, baseline, reference, learned)}


def modes_of(policy: YouthPolicy, skip_youth: bool, baseline: bool, reference: bool,
             learned: bool = True) -> tuple[str, ...]:
    """The modes ``evaluate`` runs, in order (the learned detour with the baseline, when the
    policy holds one and ``learned``)."""
    return ((() if skip_youth else ("youth",))
            + (("learned",) if baseline and learned and policy.detour_q is not None else ())
            + (("paper", "pursuit", "random") if baseline else ())
            + (("reference",) if reference else ()))


@dataclass
class YouthAgent:
    """One robot's coordinated behaviour on the bus, decision for decision as ``run``."""

    policy: YouthPolicy
    seed: int = 0
    start_frame: int | None = None
    contact_frame: int | None = None
    action: int = STOP_ACTION
    avoid_action: int = STOP_ACTION
    active: bool = False
    latched: int = 0
    collisions: int = 0
    results: list[EpisodeEnd] = dataclasses.field(default_factory=list)
    mode: str = "youth"  # youth: the committed detour over the memory; paper: §5's rule

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng(self.seed)
        # this frame's decision: (behaviour, state, previous action, reward, action), or None
        self.decided: Decision | None = None  # this frame's decision, if it took one
        self.trk_p = pursuit.Tracker(1, self.policy.pursuit_cfg.width)
        self.trk_o = pursuit.Tracker(1, self.policy.track_cfg.width)
        self.detour = (Detour(DetourConfig(), self.policy.geometry)
                       if self.policy.geometry is not None and self.mode == "youth" else None)

    def begin(self, frame_seq: int) -> None:
        """A new episode starts at ``frame_seq`` (the operator has pointed at the target)."""
        self.start_frame, self.contact_frame = frame_seq, None
        self.trk_p.reset(np.array([0]))
        self.trk_o.reset(np.array([0]))
        self.action = self.avoid_action = STOP_ACTION
        self.active, self.latched, self.collisions = False, 0, 0
        if self.detour is not None:
            self.detour.reset()

    def contact(self, frame_seq: int) -> None:
        """The contact event for ``frame_seq`` (the ball is touched)."""
        if self.start_frame is not None and frame_seq >= self.start_frame:
            self.contact_frame = frame_seq

    def collision(self) -> None:
        """A collision event in the running episode."""
        if self.start_frame is not None:
            self.collisions += 1

    def observe(self, frame_seq: int, t_found: bool, t_x: float, t_size: float, o_found: bool,
                o_x: float, o_size: float, t_y: float = 0.0, memory: np.ndarray | None = None,
                motion: np.ndarray | None = None) -> tuple[int, int, bool, EpisodeEnd | None]:
        """(pursuit action, avoidance action, avoidance active, episode end or None); the
        tracker's memory and motion feed the detour (mode youth), the boxes §5's rule."""
        self.decided = None
        if self.start_frame is None or frame_seq < self.start_frame:
            return STOP_ACTION, STOP_ACTION, False, None
        k = frame_seq - self.start_frame
        done = self.contact_frame is not None and frame_seq >= self.contact_frame
        if done:  # the contact's reward ends the episode
            self.decided = Decision("avoid" if self.active else "pursuit", -1,
                                    int(self.trk_p.prev_action[0]), 1.0, STOP_ACTION)
        if done or k >= self.policy.cfg.max_steps:
            end = EpisodeEnd(done, k, self.collisions)
            self.results.append(end)
            self.start_frame = None
            self.action = self.avoid_action = STOP_ACTION
            return STOP_ACTION, STOP_ACTION, False, end
        if k % self.policy.pursuit_cfg.frames_per_action == 0:
            p = self.policy
            f = lambda v: np.array([v])  # noqa: E731
            s_p = self.trk_p.state(p.pursuit_cfg, f(t_found), f(t_x), f(t_size))
            s_o = self.trk_o.state(p.track_cfg, f(o_found), f(o_x), f(o_size))
            self.action = int(pursuit.greedy(p.q_pursuit, s_p, None)[0])
            if self.detour is not None:
                self.avoid_action, self.active = self.detour.decide(
                    np.zeros((0, 4)) if memory is None else memory,
                    np.zeros(2) if motion is None else motion, t_found, t_x, t_y, t_size,
                    self.action)
            else:
                now = bool(p.switch(f(t_found), f(t_size), f(o_found), f(o_size))[0])
                self.latched = int(p.relatch(self.latched, now))
                self.active = self.latched > 0
                self.avoid_action = int(p.avoid[s_o[0]])
            chosen = self.avoid_action if self.active else self.action
            s = int((s_o if self.active else s_p)[0])
            self.decided = Decision("avoid" if self.active else "pursuit", s, s % N_ACTIONS,
                                    0.0, chosen)
            self.trk_p.prev_action = f(chosen)
            self.trk_o.prev_action = f(chosen)
            if self.detour is not None:
                self.detour.moved(chosen, p.pursuit_cfg.frames_per_action)
        return self.action, self.avoid_action, self.active, None
