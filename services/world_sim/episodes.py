"""world_sim's episodes without I/O: what a frame says happened since the last one, when the
parents' own episode is over, whose start the next one is (§4.1's parents), and the world a
reset request asks for. The node publishes what these decide."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roboinfant.messages import msgs
from roboinfant.world_sim import envs
from roboinfant.world_sim.core import World
from roboinfant.world_sim.parents import Parents


@dataclass(frozen=True)
class Causes:
    """What a frame carries of its episode: a first contact with the ball, a new collision,
    and the operator's one pointing at the target."""

    contact: bool
    collision: bool
    pointed: bool


@dataclass
class Episode:
    """The running episode: its number, its first frame, what the robot did in it, and
    whether the parents chose its start."""

    number: int = 0
    first_frame: int = 0
    touched: bool = False
    collisions: int = 0
    pointing: bool = False  # the operator has yet to point at the target (once an episode)
    parents: Parents | None = None
    theirs: bool = False  # the start was the parents' choice

    def causes(self, touched: bool, collisions: int) -> Causes:
        """The frame's causes since the last frame; each is said once."""
        out = Causes(contact=touched and not self.touched, collision=collisions > self.collisions,
                     pointed=self.pointing)
        self.touched = self.touched or touched
        self.collisions = max(self.collisions, collisions)
        self.pointing = False
        return out

    def over(self, curriculum: str, frames_sent: int, episode_frames: int) -> bool:
        """Parents on their own (``curriculum`` set): the episode is over once the robot has
        touched the ball (its contact frame was seen) or after ``episode_frames`` frames."""
        return bool(curriculum) and (self.touched
                                     or frames_sent - self.first_frame >= episode_frames)

    def next(self, first_frame: int, parents: Parents | None, theirs: bool,
             has_target: bool) -> Episode:
        """The episode after this one (the parents hear how this one went if it was theirs)."""
        if self.theirs and self.parents is not None:
            self.parents.ended(self.touched)
        return Episode(self.number + 1, first_frame, pointing=has_target, parents=parents,
                       theirs=theirs)


def parents_of(kind: str, current: Parents | None, camera, radius: float,
               seed: int) -> Parents:
    """The parents running curriculum ``kind`` (lem or whole): ``current`` if they run it,
    else new ones for a ball of ``radius``."""
    if current is not None and current.lem == (kind == "lem"):
        return current
    return Parents(camera, radius, lem=kind == "lem", seed=seed)


def start_of(parents: Parents) -> tuple[tuple[float, float, float], tuple[float, float]]:
    """(robot pose, ball position) of the parents' next start: the robot at the origin, the
    ball at their distance and bearing."""
    d, b = parents.start()
    return (0.0, 0.0, 0.0), (d * np.cos(b), d * np.sin(b))


def requested(req: msgs.ResetRequest, world: World, current: Parents | None, seed: int,
              dt: float) -> tuple[World, Parents | None, envs.Env]:
    """The world a reset request asks for (its environment, seed, pose and ball, or a start
    of distance and bearing, or the parents' next start), and the parents that run it;
    ValueError when it names an unknown environment, is malformed, or places the robot or the
    ball inside an obstacle. ``seed``: world_sim's own (the parents are seeded with it)."""
    env = envs.load(req.env) if req.env else world.env
    room = seed if req.seed < 0 else req.seed
    pose = tuple(req.pose) if req.pose.size else None
    target = tuple(req.target) if req.target.size else None
    parents = current
    if req.parents:
        if env.target_spec() is None:
            raise ValueError(f"environment {env.name} has no ball for the parents")
        parents = parents_of(req.parents, current, world.camera, env.target_radius, seed)
        pose, target = start_of(parents)
    elif req.start.size:
        if req.start.size != 2:
            raise ValueError("start needs distance and bearing")
        d, b = float(req.start[0]), float(req.start[1])
        pose, target = (0.0, 0.0, 0.0), (d * np.cos(b), d * np.sin(b))
    if pose is not None and len(pose) != 3:
        raise ValueError("pose needs three numbers: x, y, theta")
    if target is not None and len(target) != 2:
        raise ValueError("target needs two numbers: x, y")
    new = World(env, seed=room, dt=dt)
    new.reset(pose, target)
    st = new.state
    ball = None if st.target is None else tuple(st.target)
    spec = env.target_spec()
    envs.check_layout(env.name, new.obstacle_list, tuple(st.pose), ball, env.target_radius,
                      None if spec is None else (spec.motion, spec.speed, spec.path_radius))
    return new, parents, env
