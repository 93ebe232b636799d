"""The geometric youth worlds: rooms placed for many robots at once, and each robot's obstacle
memory fed what the tracker's detection would report (the fast path for many rooms)."""

from __future__ import annotations

import numpy as np

from roboinfant.science.obstacle_memory import MemoryConfig, ObstacleMemory, sighting
from roboinfant.world_sim import envs, physics
from roboinfant.world_sim.geometric import GeometricWorld, WorldBody


def geometric_youth(env: str, body: WorldBody | None = None, noise_px: float = 0.0):
    """A factory of geometric worlds placed in ``env``'s rooms, one per seed (or, given a
    grade, in the parents' graded youth rooms of that grade, ``layouts.graded``), moving and
    seeing by ``body``: a trainer's is the robot's model of itself (``self_model``); None, an
    evaluation's and the planner's, is the environment's true body."""
    from roboinfant.lab.childhood import true_body
    from roboinfant.world_sim import layouts
    environment = envs.load(env)
    spec = environment.target_spec()
    if spec is None:
        raise ValueError(f"environment {env!r} has no target")
    moves = body or true_body(environment)

    def make(seeds: list[int], grade: int | None = None) -> GeometricWorld:
        rooms = [layouts.draw(environment, s) if grade is None
                 else layouts.graded(environment, s, grade) for s in seeds]
        slots = max([len(r.obstacles) for r in rooms] + [1])
        world = moves.world(len(seeds), target=spec, noise_px=noise_px, max_obstacles=slots)
        for i, room in enumerate(rooms):
            world.place(i, room.ball, room.obstacles)
        return world
    return make


class GeometricYouth:
    """A placed geometric world and each robot's obstacle memory: what the tracker's detection
    would report of every obstacle in view (its floor centre and radius from where it meets the
    floor, through the robot's own ``FloorGeometry``; missed at the sensor's rate, none cut off
    at the image side), carried by odometry between sightings."""

    def __init__(self, world, geometry, memory=None, noise_px: float = 1.5,
                 seed: int = 0) -> None:
        self.world, self.geometry, self.n = world, geometry, world.n
        self.memories = [ObstacleMemory(memory or MemoryConfig(), geometry)
                         for _ in range(world.n)]
        self.noise_px = noise_px
        self.rng = np.random.default_rng([seed, 0x5EE])
        self._sight()

    def __getattr__(self, name: str):
        return getattr(self.world, name)

    def _sight(self) -> None:
        wd = self.world
        m = wd.obs_r.shape[1]
        ang = physics.SILHOUETTE_ANGLES
        oxy = wd.obstacle_xy()
        rim = np.stack([oxy[..., 0, None] + wd.obs_r[..., None] * np.cos(ang),
                        oxy[..., 1, None] + wd.obs_r[..., None] * np.sin(ang),
                        np.zeros((self.n, m, len(ang)))], axis=-1)
        uv, z = physics.project(wd.camera, wd.pose, rim.reshape(self.n, -1, 3))
        uv, z = uv.reshape(self.n, m, len(ang), 2), z.reshape(self.n, m, len(ang))
        w, h = wd.camera.width, wd.camera.height
        for i, mem in enumerate(self.memories):
            cs, rs = [], []
            for k in np.flatnonzero(wd.obs_active[i]):
                u, v = uv[i, k, :, 0], uv[i, k, :, 1]
                if (z[i, k] <= 0.02).any() or u.min() < 0 or u.max() > w - 1 or v.max() > h - 1 \
                        or v.max() < 0 or self.rng.random() < wd.sensor.miss:
                    continue  # its base not wholly in view (its centre unknown), or missed
                e = self.rng.normal(0, self.noise_px, 3)
                box = np.array([u.min() + e[0], 0.0, u.max() - u.min() + e[1], 0.0])
                c, r = sighting(self.geometry, box, float(v.max()) + e[2])
                cs.append(c)
                rs.append(r)
            mem.see(np.array(cs).reshape(-1, 2), np.array(rs))

    def memory(self, i: int) -> np.ndarray:
        """Robot ``i``'s remembered obstacles (m, 4)."""
        return self.memories[i].table()

    def motion(self, i: int) -> np.ndarray:
        """Robot ``i``'s odometry motion now (tau, rho)."""
        return self.memories[i].motion

    def step(self, actions: np.ndarray) -> np.ndarray:
        """One frame: the world, then each robot's odometry and sightings."""
        onset = self.world.step(actions)
        for i, mem in enumerate(self.memories):
            mem.step(int(actions[i]))
        self._sight()
        return onset
