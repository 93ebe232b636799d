"""Avoidance as a committed detour, over the obstacle memory (youth, §5).

The switching condition reads the memory and the floor distance: avoidance takes control when a
remembered obstacle lies in the way to the target (within ``lookahead`` camera heights along the
target's bearing and nearer to that line than the footprint, the obstacle's radius and a margin),
or when pursuit's own action would carry the footprint into one. Obstacles whose gap is
narrower than the robot's width (twice the footprint) are one wall (``walls``), gone round as
one. It then picks a side, the one whose outermost tangent turns least from the target's
bearing (for one obstacle: away from its offset), and keeps it until no member of the wall is
ahead of the axle and in the way; the same wall met again soon after keeps that side. Each
decision it takes the action whose predicted path (each action's learned motion, babyhood) ends
nearest the tangent beside the wall's outermost member on that side without touching any
remembered obstacle. A designed behaviour on learned perception and motion; the paper's learned
rule stays beside it as ``youth.YouthPolicy``. Pure numpy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roboinfant.runtime.config import doc
from roboinfant.science.actions import N_ACTIONS, STOP_ACTION
from roboinfant.science.drawing import DRAWING
from roboinfant.science.egomotion import FloorGeometry, carry
from roboinfant.science.obstacle_memory import LAG_GAIN
from roboinfant.science.reach import ball_sighting

# a remembered obstacle this near (camera heights) where one was at the last decision is that
# one: the obstacle gone round, or the wall last gone round
SAME_PLACE = 0.6


@dataclass(frozen=True)
class DetourConfig:
    """The detour's settings (lengths in camera heights)."""

    footprint: float = doc("the bumper's radius in camera heights where childhood learned none "
                           "(the designer's drawing: science.drawing; the learned reach is "
                           "the geometry's, science.reach)", DRAWING.footprint)
    margin: float = doc("clearance kept beyond the footprint and the obstacle's radius", 0.3)
    lookahead: float = doc("an obstacle farther along the way than this is not yet in it", 3.5)
    horizon: int = doc("frames an action's predicted path is followed", 16)
    touch: float = doc("a predicted path nearer than this beyond footprint and radius touches",
                       0.12)
    squeeze: float = doc("a gap between two remembered obstacles narrower than the robot's "
                         "width (twice the footprint) and this is no way through: they are "
                         "gone round as one wall", 0.0)
    keep_side: int = doc("decisions after a detour ends within which meeting the same wall "
                         "again goes round it on the same side", 10)
    lag_gain: float = doc("the wheels' lag in the prediction, share per frame, where babyhood "
                          "did not learn it (the drawing's)", LAG_GAIN)


def walls(xy: np.ndarray, r: np.ndarray, footprint: float, squeeze: float) -> np.ndarray:
    """(m,) a label per remembered obstacle: obstacles joined (directly or through others) by
    a gap narrower than the robot's width and ``squeeze`` share one label, a wall to be gone
    round as one."""
    label = np.arange(len(xy))
    if len(xy) < 2:
        return label
    d = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    near = d - r[:, None] - r[None, :] < 2 * footprint + squeeze
    for _ in range(len(xy)):  # spread the smallest label over each joined set
        spread = np.where(near, label[None, :], len(xy)).min(axis=1)
        if (spread == label).all():
            break
        label = spread
    return label


def _reaching(members: np.ndarray, xy: np.ndarray, clear: np.ndarray) -> np.ndarray:
    """The indices of a wall's members whose clearance circles reach ahead of the axle (all
    of them where none does): those passed already no longer bound the way round."""
    reach = members & (xy[:, 0] + clear > 0.0)
    return np.flatnonzero(reach if reach.any() else members)


def _tangents(xy: np.ndarray, clear: np.ndarray, bearing: float
              ) -> tuple[np.ndarray, np.ndarray]:
    """Each obstacle's bearing relative to ``bearing`` and the half-angle its clearance circle
    spans from the robot (a right angle and more from inside it)."""
    dist = np.hypot(xy[:, 0], xy[:, 1])
    rel = np.angle(np.exp(1j * (np.arctan2(xy[:, 1], xy[:, 0]) - bearing)))
    off = np.where(dist > clear, np.arcsin(np.clip(clear / np.maximum(dist, 1e-6), 0, 1)),
                   np.pi / 2 + 0.5 * (clear - dist) / np.maximum(clear, 1e-6))
    return rel, off


def paths(geometry: FloorGeometry, motion: np.ndarray, frames: int, lag_gain: float
          ) -> np.ndarray:
    """(25, frames, 2) the robot's predicted positions, in the present robot frame, holding
    each action from the present motion (tau, rho) through the wheels' lag."""
    tau = np.full(N_ACTIONS, float(motion[0]))
    rho = np.full(N_ACTIONS, float(motion[1]))
    pose = np.zeros((N_ACTIONS, 3))
    out = np.empty((N_ACTIONS, frames, 2))
    for k in range(frames):
        tau = tau + lag_gain * (geometry.tau - tau)
        rho = rho + lag_gain * (geometry.rho - rho)
        mid = pose[:, 2] + rho / 2
        pose = pose + np.stack([tau * np.cos(mid), tau * np.sin(mid), rho], axis=1)
        out[:, k] = pose[:, :2]
    return out


@dataclass
class Detour:
    """One robot's detour state: the obstacle it goes round (its remembered centre) and the
    side, and the target's last known bearing."""

    cfg: DetourConfig
    geometry: FloorGeometry

    def __post_init__(self) -> None:
        # the bumper's radius: as childhood learned it from its contacts, else the drawing's
        self.footprint = self.geometry.reach_or(self.cfg.footprint)
        self.reset()

    def reset(self) -> None:
        """A new episode: no detour, the target not yet placed."""
        self.around: np.ndarray | None = None
        self.side = 0
        self.target: np.ndarray | None = None  # the ball's floor centre, camera heights
        self.ball_r = 0.0
        self.passed: np.ndarray | None = None  # the last detour's obstacle when it ended
        self.passed_side, self.passed_age = 0, 0  # its side; decisions since

    def moved(self, action: int, frames: int) -> None:
        """The robot held ``action`` for ``frames``: the ball's remembered floor point moves
        with it (each action's own motion; the ball may move, so a sighting replaces it)."""
        if self.target is not None:
            self.target = self._carried(self.target, action, frames)
        if self.passed is not None:  # the wall last gone round, too
            self.passed = self._carried(self.passed, action, frames)
            self.passed_age += 1

    def _carried(self, point: np.ndarray, action: int, frames: int) -> np.ndarray:
        """A floor point of the robot frame after ``frames`` of ``action``'s own motion."""
        x, y = point
        for _ in range(frames):
            x, y = carry(x, y, self.geometry.tau[action], self.geometry.rho[action])
        return np.array([x, y], float)

    def _see_target(self, x: float, y: float, size: float) -> None:
        """The ball's floor centre and radius from its image, as a sphere on the floor
        (``science.reach.ball_sighting``)."""
        centre, r = ball_sighting(self.geometry, x, y, size)
        if np.isfinite(centre).all():
            self.target, self.ball_r = centre, r

    def decide(self, memory: np.ndarray, motion: np.ndarray, target_found: bool,
               target_x: float, target_y: float, target_size: float, pursuit_action: int
               ) -> tuple[int, bool]:
        """(action, avoidance active) for this decision. ``memory`` (m, 4) is the remembered
        obstacles (x, y, radius, age), ``motion`` the present (tau, rho); the target's image
        centre and diameter, px, when found."""
        cfg = self.cfg
        if target_found:
            self._see_target(target_x, target_y, target_size)
        reach = cfg.lookahead
        bearing = 0.0
        if self.target is not None:
            bearing = float(np.arctan2(self.target[1], self.target[0]))
            reach = min(reach, float(np.hypot(*self.target)) + 0.2)
        mem = np.asarray(memory, float).reshape(-1, 4)
        if self.target is not None and len(mem):  # the ball itself, seen moving as obstacles do
            ball = np.hypot(*(mem[:, :2] - self.target).T) < self.ball_r + mem[:, 2] + 0.3
            mem = mem[~ball]
        xy, r = mem[:, :2], mem[:, 2]
        clear = self.footprint + r + cfg.margin
        cb, sb = np.cos(bearing), np.sin(bearing)
        along = xy[:, 0] * cb + xy[:, 1] * sb
        across = -xy[:, 0] * sb + xy[:, 1] * cb
        blocked = (along > -0.2) & (along < reach) & (np.abs(across) < clear)
        pred = paths(self.geometry, motion, cfg.horizon, self.geometry.lag_or(cfg.lag_gain))
        gap = self._gaps(pred, xy, r)  # (25, m) closest approach beyond the footprint
        hits = gap[pursuit_action] < cfg.touch
        in_way = (xy[:, 0] >= 0.0) & (blocked | hits)  # ahead of the axle and in the way
        wall = walls(xy, r, self.footprint, cfg.squeeze)
        if self.around is not None:  # follow the committed obstacle's wall in the memory
            k = self._find(xy)
            if k < 0 or not in_way[wall == wall[k]].any():
                if k >= 0:  # the wall left behind, and its side, to be kept if met again
                    self.passed, self.passed_side, self.passed_age = xy[k].copy(), self.side, 0
                self.around, self.side = None, 0  # forgotten, behind the axle, or out of the way
            else:
                self.around = xy[self._outermost(wall == wall[k], xy, clear, bearing)]
        if self.around is None:
            blocking = np.flatnonzero(blocked | hits)
            if not len(blocking):
                return pursuit_action, False
            k = int(blocking[np.argmin(np.hypot(*xy[blocking].T))])
            self.side = self._side(wall == wall[k], xy, clear, bearing)
            if self._passed_lately(xy[wall == wall[k]]):
                self.side = self.passed_side  # the same wall again: the same side
            self.around = xy[self._outermost(wall == wall[k], xy, clear, bearing)]
        k = self._find(xy)
        action = self.act(xy[k], float(clear[k]), pred, gap)
        if action == STOP_ACTION and len(xy) > 1:
            # the way round it is blocked by another remembered obstacle (every action that
            # moves would touch one): go round the nearest of those first
            touched = np.flatnonzero((gap < cfg.touch).any(axis=0))
            others = [j for j in touched if j != k]
            if others:
                j = int(min(others, key=lambda j: np.hypot(*xy[j])))
                self.around = xy[j]
                self.side = -1 if across[j] > 0 else 1
                action = self.act(xy[j], float(clear[j]), pred, gap)
        return action, True

    def _passed_lately(self, members_xy: np.ndarray) -> bool:
        """Whether a wall (its members' centres) is the one the last detour went round, met
        again within ``keep_side`` decisions of its end."""
        if self.passed is None or self.passed_age >= self.cfg.keep_side:
            return False
        return bool(np.hypot(*(members_xy - self.passed).T).min() < SAME_PLACE)

    def _side(self, members: np.ndarray, xy: np.ndarray, clear: np.ndarray, bearing: float
              ) -> int:
        """The side to pass a wall of obstacles (``members``) on: the one whose outermost
        tangent turns least from the target's bearing (+1 left of it, -1 right; for one
        obstacle, away from its offset)."""
        idx = _reaching(members, xy, clear)
        rel, off = _tangents(xy[idx], clear[idx], bearing)
        return 1 if (rel + off).max() < -(rel - off).min() else -1

    def _outermost(self, members: np.ndarray, xy: np.ndarray, clear: np.ndarray,
                   bearing: float) -> int:
        """The member of a wall whose tangent on the committed side lies outermost: the one
        to go round."""
        idx = _reaching(members, xy, clear)
        rel, off = _tangents(xy[idx], clear[idx], bearing)
        return int(idx[np.argmax(self.side * rel + off)])

    def act(self, around: np.ndarray, clear: float, pred: np.ndarray, gap: np.ndarray) -> int:
        """The action while going round the obstacle at ``around`` (robot frame) with clearance
        radius ``clear``: toward the tangent to that circle on the committed side (straight
        away round it from inside the circle)."""
        dist = float(np.hypot(*around))
        centre = float(np.arctan2(around[1], around[0]))
        off = np.arcsin(min(clear / dist, 1.0)) if dist > 1e-6 else np.pi / 2
        if dist < clear:
            off = np.pi / 2 + 0.5 * (clear - dist) / clear
        return self._steer(centre + self.side * off, pred, gap)

    def _steer(self, want: float, pred: np.ndarray, gap: np.ndarray) -> int:
        """The action whose predicted path turns the robot most nearly to heading ``want`` and
        goes farthest that way, touching no remembered obstacle."""
        end = pred[:, -1]
        step = pred[:, -1] - pred[:, -2]
        heading = np.arctan2(step[:, 1], step[:, 0])
        still = np.hypot(*step.T) < 1e-4
        turned = np.where(still, 0.0, heading)
        err = np.abs(np.angle(np.exp(1j * (turned - want))))
        # a turn in place: its heading is the pose's, which paths() does not return; use the
        # turn it makes (rho per frame over the horizon)
        spin = np.abs(self.geometry.tau) < 0.2 * np.abs(self.geometry.tau).max()
        spun = self.geometry.rho * self.cfg.horizon
        err = np.where(spin, np.abs(np.angle(np.exp(1j * (spun - want)))), err)
        ahead = end @ np.array([np.cos(want), np.sin(want)])
        touch = self.touching(gap)
        back = self.geometry.tau < -0.2 * np.abs(self.geometry.tau).max()
        cost = err - 1.0 * ahead + 100.0 * touch + 0.5 * back
        return int(np.argmin(cost))

    def touching(self, gap: np.ndarray) -> np.ndarray:
        """(25,) the actions whose predicted path comes nearer a remembered obstacle than
        ``touch`` beyond footprint and radius (``gap``: ``_gaps``)."""
        return (gap.min(axis=1) < self.cfg.touch if gap.shape[1]
                else np.zeros(N_ACTIONS, bool))

    def _find(self, xy: np.ndarray) -> int:
        if self.around is None or not len(xy):
            return -1
        d = np.hypot(*(xy - self.around).T)
        k = int(np.argmin(d))
        return k if d[k] < SAME_PLACE else -1

    def _gaps(self, pred: np.ndarray, xy: np.ndarray, r: np.ndarray) -> np.ndarray:
        """(25, m) each action's closest approach to each obstacle, beyond footprint + radius."""
        if not len(xy):
            return np.full((N_ACTIONS, 0), np.inf)
        d = np.hypot(pred[:, :, None, 0] - xy[None, None, :, 0],
                     pred[:, :, None, 1] - xy[None, None, :, 1])
        return d.min(axis=1) - self.footprint - r[None]

