"""The robot's memory of obstacles: each one's place on the floor, kept after it leaves the view.

A sighting is an obstacle's centre on the floor (robot frame, camera heights) and its radius,
from where it meets the floor (``egomotion.FloorGeometry``). Between sightings every remembered
place is carried by the robot's own motion as babyhood learned it (each action's forward step
and turn, through the wheels' lag), never by the simulator's truth. Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from roboinfant.runtime.config import doc
from roboinfant.science.drawing import DRAWING
from roboinfant.science.egomotion import FloorGeometry, carry

# the drawing's lag as a share per frame: where no flow measures it and babyhood learned none
LAG_GAIN = DRAWING.lag_share


@dataclass(frozen=True)
class MemoryConfig:
    """How sightings become remembered obstacles and when they are forgotten."""

    match: float = doc("a sighting this near a remembered centre is that obstacle, camera "
                       "heights", 0.45)
    smooth: float = doc("weight of a new sighting against the remembered place", 0.5)
    forget_behind: float = doc("forgotten this far behind the axle, camera heights", 2.0)
    max_age: int = doc("frames an obstacle is remembered without being seen again", 900)
    lag_gain: float = doc("odometry: share of the step from the old motion to the commanded "
                          "one per frame (the wheels' lag), when no flow measures it", LAG_GAIN)
    slots: int = doc("obstacles remembered at most (the oldest go first)", 16)


@dataclass
class ObstacleMemory:
    """One robot's remembered obstacles: centre (x, y), radius, frames since seen."""

    cfg: MemoryConfig
    geometry: FloorGeometry
    xy: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))
    radius: np.ndarray = field(default_factory=lambda: np.zeros(0))
    age: np.ndarray = field(default_factory=lambda: np.zeros(0, int))
    motion: np.ndarray = field(default_factory=lambda: np.zeros(2))  # (tau, rho) now

    def reset(self) -> None:
        """A new episode: nothing remembered, the robot standing still."""
        self.xy, self.radius = np.zeros((0, 2)), np.zeros(0)
        self.age, self.motion = np.zeros(0, int), np.zeros(2)

    def step(self, action: int | None, mu: float | None = None) -> None:
        """One frame of the robot's motion under ``action`` (None: unknown, the motion goes
        on): the motion moves ``mu`` (the detector's measured blend; else the configured lag
        gain) of the way to the action's own, and every remembered place is carried by it."""
        if action is not None:
            g = self.geometry.lag_or(self.cfg.lag_gain) if mu is None else float(mu)
            want = np.array([self.geometry.tau[action], self.geometry.rho[action]])
            self.motion = self.motion + g * (want - self.motion)
        if len(self.xy):
            x, y = carry(self.xy[:, 0], self.xy[:, 1], self.motion[0], self.motion[1])
            self.xy = np.stack([x, y], axis=1)
        self.age = self.age + 1
        keep = (self.xy[:, 0] > -self.cfg.forget_behind) & (self.age <= self.cfg.max_age)
        self._keep(keep)

    def see(self, centres: np.ndarray, radii: np.ndarray) -> None:
        """Sightings (k, 2) centres and (k,) radii: each updates the nearest remembered obstacle
        within ``match`` (one sighting each) or is remembered as a new one."""
        centres = np.asarray(centres, float).reshape(-1, 2)
        radii = np.asarray(radii, float).reshape(-1)
        taken = np.zeros(len(self.xy), bool)
        new_xy, new_r = [], []
        for c, r in zip(centres, radii, strict=True):
            if not np.isfinite(c).all() or not np.isfinite(r):
                continue
            d = np.hypot(*(self.xy - c).T) if len(self.xy) else np.zeros(0)
            d = np.where(taken, np.inf, d)
            k = int(np.argmin(d)) if len(d) else -1
            if k >= 0 and d[k] <= self.cfg.match + self.radius[k] + r:
                w = self.cfg.smooth
                self.xy[k] = (1 - w) * self.xy[k] + w * c
                self.radius[k] = max((1 - w) * self.radius[k] + w * r, r)
                self.age[k] = 0
                taken[k] = True
            else:
                new_xy.append(c)
                new_r.append(r)
        if new_xy:
            self.xy = np.vstack([self.xy, np.array(new_xy)])
            self.radius = np.concatenate([self.radius, new_r])
            self.age = np.concatenate([self.age, np.zeros(len(new_xy), int)])
        if len(self.xy) > self.cfg.slots:
            order = np.argsort(self.age, kind="stable")[: self.cfg.slots]
            self._keep(np.isin(np.arange(len(self.xy)), order))

    def _keep(self, keep: np.ndarray) -> None:
        self.xy, self.radius, self.age = self.xy[keep], self.radius[keep], self.age[keep]

    def table(self) -> np.ndarray:
        """(m, 4) x, y, radius, age: what the tracker/obstacles stream carries."""
        return np.column_stack([self.xy, self.radius, self.age]).astype(np.float32).reshape(
            -1, 4)


def sighting(geometry: FloorGeometry, box: np.ndarray, base_v: float | None = None
             ) -> tuple[np.ndarray, float]:
    """An obstacle's floor centre (x, y) and radius, camera heights, from its image box
    (x, y, w, h) whose lowest row (or ``base_v``) is where it meets the floor: the floor point
    below the box's centre column, pushed back by the radius that its width spans there."""
    bx, by, bw, bh = (float(v) for v in box)
    u, v = bx + bw / 2, by + bh if base_v is None else base_v
    x, y = geometry.floor_point(np.array(u), np.array(v))
    x, y = float(x), float(y)
    if not (np.isfinite(x) and np.isfinite(y)) or x <= 0:
        return np.array([np.nan, np.nan]), float("nan")
    s, c = np.sin(geometry.tilt), np.cos(geometry.tilt)
    depth = c * x + s  # the camera's depth of that floor point
    r = bw / 2 * depth / geometry.focal
    rng = np.hypot(x, y)
    return np.array([x, y]) * (rng + r) / rng, r
