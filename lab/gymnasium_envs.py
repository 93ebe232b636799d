"""The worlds as Gymnasium environments, registered on import:

- ``RoboInfant/Pursuit-v0``: the geometric world; observation the paper's state index (2300
  discrete states, §4.2.2), 25 actions held ``frames_per_action`` frames, reward 1 on contact,
  terminated on contact, truncated at the frame limit. Its vectorised form steps the batched
  geometric world (``gymnasium.make_vec(..., vectorization_mode="vector_entry_point")``).
- ``RoboInfant/PursuitPixels-v0``: the same task seen as the 240x320 uint8 camera image, through
  world_sim's renderer.
- ``RoboInfant/Youth-v0`` and ``RoboInfant/YouthMoving-v0``: the youth rooms (§5) in the
  geometric world; observation (pursuit state, obstacle-tracking state); collisions in ``info``.

Starts are drawn from the environment's seeded generator exactly as the project's evaluation draws
them (``pursuit.in_view_starts``), so the trainer's numbers and a plain loop over the env agree.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv

from roboinfant.lab import childhood
from roboinfant.learner import pursuit
from roboinfant.learner.pursuit import N_STATES, PursuitConfig
from roboinfant.science.actions import CAMERA_HEIGHT, CAMERA_WIDTH, N_ACTIONS


def _action(action: Any) -> int:
    """One of the 25 actions, or ValueError naming what was given (numpy would wrap -1 to the
    last action and fail on 25 with an IndexError)."""
    try:
        a = int(action)
    except (TypeError, ValueError, OverflowError):
        raise ValueError(f"action {action!r} is not one of 0..{N_ACTIONS - 1}") from None
    if a != action or not 0 <= a < N_ACTIONS:
        raise ValueError(f"action {action!r} is not one of 0..{N_ACTIONS - 1}")
    return a


def _actions(actions: Any, n: int) -> np.ndarray:
    """``n`` actions, each one of the 25, or ValueError."""
    a = np.asarray(actions)
    bad = ValueError(f"need {n} whole actions in 0..{N_ACTIONS - 1}, got {actions!r}")
    if a.size != n:
        raise bad
    if not np.issubdtype(a.dtype, np.integer):
        try:
            f = a.astype(float)
        except (TypeError, ValueError):
            raise bad from None
        if not np.all(np.isfinite(f)) or np.any(f != np.round(f)):
            raise bad
    a = a.astype(int).reshape(n)
    if np.any((a < 0) | (a >= N_ACTIONS)):
        raise bad
    return a


def _start(options: dict[str, Any]) -> tuple[np.ndarray, np.ndarray]:
    """The ball's distance (m, above 0, at most 10) and bearing (rad, finite) from
    ``options``, or ValueError."""
    d, b = float(options["distance"]), float(options.get("bearing", 0.0))
    if not 0 < d <= 10 or not np.isfinite(b):
        raise ValueError(f"options distance {d!r} must be in (0, 10] m and bearing {b!r} "
                         "finite")
    return np.array([d]), np.array([b])


def _config(max_steps: int, frames_per_action: int) -> PursuitConfig:
    cfg = PursuitConfig(max_steps=max_steps, frames_per_action=frames_per_action)
    cfg.validate()
    return cfg


class PursuitEnv(gym.Env):
    """Pursuit in the geometric world (one robot)."""

    metadata = {"render_modes": [], "render_fps": 30}

    def __init__(self, env: str = "target", max_steps: int = 300, frames_per_action: int = 4,
                 render_mode: str | None = None) -> None:
        self.cfg = _config(max_steps, frames_per_action)
        self.env_name = env
        self.make = childhood.geometric_maker(self.cfg, env, noise=0.0)
        self.world = self.make(1)
        self.trk = pursuit.Tracker(1, self.cfg.width)
        self.observation_space = spaces.Discrete(N_STATES)
        self.action_space = spaces.Discrete(N_ACTIONS)
        self.render_mode = render_mode
        self.frames = 0

    def _state(self) -> int:
        obs = self.world.observe()
        return int(self.trk.state(self.cfg, obs.found, obs.x, obs.size)[0])

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[int, dict]:
        """A start of the whole task with the ball in view (``options``: distance, bearing)."""
        super().reset(seed=seed)
        if options and "distance" in options:
            d, b = _start(options)
        else:
            d, b = pursuit.in_view_starts(self.cfg, self.make, self.np_random, 1,
                                          self.cfg.lem_levels - 1)
        self.world.reset(np.array([0]), d, b)
        self.trk = pursuit.Tracker(1, self.cfg.width)
        self.frames = 0
        return self._state(), {"distance": float(d[0]), "bearing": float(b[0])}

    def step(self, action: int) -> tuple[int, float, bool, bool, dict]:
        """Hold the action ``frames_per_action`` frames (eq. (1) in the geometric world)."""
        a = np.array([_action(action)])
        hit, taken = pursuit.hold(self.world, a, self.cfg.frames_per_action, np.ones(1, bool))
        self.trk.prev_action = a
        self.frames += int(taken[0])
        terminated = bool(hit[0]) and self.frames <= self.cfg.max_steps
        truncated = not terminated and self.frames >= self.cfg.max_steps
        return (self._state(), 1.0 if terminated else 0.0, terminated, truncated,
                {"frames": self.frames})


class PursuitVectorEnv(VectorEnv):
    """``num_envs`` pursuit worlds stepped together in one batched geometric world; an episode
    that ended is reset on the next step (Gymnasium's next-step autoreset)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(self, num_envs: int = 8, env: str = "target", max_steps: int = 300,
                 frames_per_action: int = 4, render_mode: str | None = None) -> None:
        self.cfg = _config(max_steps, frames_per_action)
        self.num_envs = num_envs
        self.make = childhood.geometric_maker(self.cfg, env, noise=0.0)
        self.world = self.make(num_envs)
        self.trk = pursuit.Tracker(num_envs, self.cfg.width)
        self.single_observation_space = spaces.Discrete(N_STATES)
        self.single_action_space = spaces.Discrete(N_ACTIONS)
        self.observation_space = spaces.MultiDiscrete(np.full(num_envs, N_STATES))
        self.action_space = spaces.MultiDiscrete(np.full(num_envs, N_ACTIONS))
        self.render_mode = render_mode
        self.frames = np.zeros(num_envs, int)
        self.ended = np.zeros(num_envs, bool)
        self._rng = np.random.default_rng()

    def _start(self, idx: np.ndarray) -> None:
        d, b = pursuit.in_view_starts(self.cfg, self.make, self._rng, len(idx),
                                      self.cfg.lem_levels - 1)
        self.world.reset(idx, d, b)
        self.trk.reset(idx)
        self.frames[idx] = 0

    def _states(self, only: np.ndarray | None = None) -> np.ndarray:
        obs = self.world.observe()
        return self.trk.state(self.cfg, obs.found, obs.x, obs.size, only=only)

    def reset(self, *, seed: int | None = None, options: dict | None = None
              ) -> tuple[np.ndarray, dict]:
        """Every world at a new start."""
        if seed is not None:
            self._rng = np.random.default_rng(seed)
        everyone = np.arange(self.num_envs)
        self._start(everyone)
        self.ended[:] = False
        return self._states(), {}

    def step(self, actions: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                 np.ndarray, dict]:
        """One decision for every world; worlds whose episode ended last step start anew."""
        a = _actions(actions, self.num_envs)
        restart = np.flatnonzero(self.ended)
        if len(restart):
            self._start(restart)
        live = ~self.ended
        hit, taken = pursuit.hold(self.world, a, self.cfg.frames_per_action, live)
        self.trk.prev_action = np.where(live, a, self.trk.prev_action)
        self.frames += taken
        terminated = hit & live & (self.frames <= self.cfg.max_steps)
        truncated = live & ~terminated & (self.frames >= self.cfg.max_steps)
        states = self._states()
        self.ended = terminated | truncated
        return (states, terminated.astype(float), terminated, truncated,
                {"frames": self.frames.copy()})


class PursuitPixelsEnv(gym.Env):
    """Pursuit seen through the camera: the observation is the rendered 240x320 grey image."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, env: str = "target", max_steps: int = 300, frames_per_action: int = 4,
                 render_mode: str | None = None) -> None:
        from roboinfant.world_sim import envs as presets
        from roboinfant.world_sim.core import World
        self.cfg = _config(max_steps, frames_per_action)
        self.preset = presets.load(env)
        if self.preset.target == "none":
            raise ValueError(f"environment {env!r} has no ball")
        self._world_cls = World
        self.make = childhood.geometric_maker(self.cfg, env, noise=0.0)
        self.table = childhood.wheel_table()
        self.world = World(self.preset, seed=0)
        self.observation_space = spaces.Box(0, 255, (CAMERA_HEIGHT, CAMERA_WIDTH), np.uint8)
        self.action_space = spaces.Discrete(N_ACTIONS)
        self.render_mode = render_mode
        self.frames = 0
        self.image = np.zeros((CAMERA_HEIGHT, CAMERA_WIDTH), np.uint8)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict]:
        """The same starts as ``Pursuit-v0`` for the same seed; the floor's noise seeded too."""
        super().reset(seed=seed)
        d, b = pursuit.in_view_starts(self.cfg, self.make, self.np_random, 1,
                                      self.cfg.lem_levels - 1)
        self.world = self._world_cls(self.preset, seed=int(self.np_random.integers(2**31)))
        self.world.reset((0.0, 0.0, 0.0), (float(d[0] * np.cos(b[0])),
                                           float(d[0] * np.sin(b[0]))))
        self.frames = 0
        self.image = self.world.render()
        return self.image, {"distance": float(d[0]), "bearing": float(b[0])}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Hold the action, render, and look."""
        wr, wl = self.table[_action(action)]
        hit = False
        for _ in range(self.cfg.frames_per_action):
            self.world.step(wr, wl)
            self.frames += 1
            if self.world.state.touched:
                hit = True
                break
        self.image = self.world.render()
        terminated = hit and self.frames <= self.cfg.max_steps
        truncated = not terminated and self.frames >= self.cfg.max_steps
        return self.image, 1.0 if terminated else 0.0, terminated, truncated, \
            {"frames": self.frames}

    def render(self) -> np.ndarray | None:
        """The camera image as RGB."""
        if self.render_mode == "rgb_array":
            return np.repeat(self.image[:, :, None], 3, axis=2)
        return None


class YouthEnv(gym.Env):
    """A youth room (§5) in the geometric world: the ball behind and between obstacles."""

    metadata = {"render_modes": [], "render_fps": 30}

    def __init__(self, env: str = "youth", max_steps: int = 900, frames_per_action: int = 4,
                 render_mode: str | None = None) -> None:
        from roboinfant.lab.geometric_youth import geometric_youth
        from roboinfant.learner import avoid
        self.cfg = _config(max_steps, frames_per_action)
        self.track_cfg = avoid.tracking_config(frames_per_action=frames_per_action)
        self.make = geometric_youth(env)
        self.observation_space = spaces.MultiDiscrete([N_STATES, N_STATES])
        self.action_space = spaces.Discrete(N_ACTIONS)
        self.render_mode = render_mode
        self.world = self.make([0])
        self.frames = 0

    def _obs(self) -> np.ndarray:
        t, o = self.world.observe(), self.world.observe_obstacle()
        return np.array([self.trk_p.state(self.cfg, t.found, t.x, t.size)[0],
                         self.trk_o.state(self.track_cfg, o.found, o.x, o.size)[0]],
                        dtype=np.int64)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[np.ndarray, dict]:
        """A room drawn from the environment's generator (``options``: room_seed)."""
        super().reset(seed=seed)
        room = int(options["room_seed"]) if options and "room_seed" in options else int(
            self.np_random.integers(2**31))
        if room < 0:
            raise ValueError(f"options room_seed {room} must be >= 0")
        self.world = self.make([room])
        self.trk_p = pursuit.Tracker(1, self.cfg.width)
        self.trk_o = pursuit.Tracker(1, self.track_cfg.width)
        self.frames, self.collisions = 0, 0
        return self._obs(), {"room_seed": room}

    def step(self, action: int) -> tuple[np.ndarray, float, bool, bool, dict]:
        """Hold the action; collisions are counted, contact ends the episode."""
        a = np.array([_action(action)])
        hit = False
        for _ in range(self.cfg.frames_per_action):
            self.collisions += int(self.world.step(a)[0])
            self.frames += 1
            if self.world.touching()[0]:
                hit = True
                break
        self.trk_p.prev_action = self.trk_o.prev_action = a
        terminated = hit and self.frames <= self.cfg.max_steps
        truncated = not terminated and self.frames >= self.cfg.max_steps
        return self._obs(), 1.0 if terminated else 0.0, terminated, truncated, \
            {"frames": self.frames, "collisions": self.collisions}


def _register() -> None:
    here = "roboinfant.lab.gymnasium_envs"
    specs = {
        "RoboInfant/Pursuit-v0": dict(entry_point=f"{here}:PursuitEnv",
                                      vector_entry_point=f"{here}:PursuitVectorEnv"),
        "RoboInfant/PursuitPixels-v0": dict(entry_point=f"{here}:PursuitPixelsEnv"),
        "RoboInfant/Youth-v0": dict(entry_point=f"{here}:YouthEnv"),
        "RoboInfant/YouthMoving-v0": dict(entry_point=f"{here}:YouthEnv",
                                          kwargs={"env": "youth-moving"}),
        "RoboInfant/YouthPassing-v0": dict(entry_point=f"{here}:YouthEnv",
                                           kwargs={"env": "youth-passing"}),
    }
    for env_id, spec in specs.items():
        if env_id not in gym.registry:
            gym.register(id=env_id, **spec)


_register()
