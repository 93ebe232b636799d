"""Actions to wheel angular velocities, and the realtime watchdog. Nothing else knows this map."""

from __future__ import annotations

from dataclasses import dataclass

from roboinfant.runtime.config import doc
from roboinfant.science.actions import LEVEL_NAMES, N_ACTIONS, N_LEVELS, STOP_ACTION, split
from roboinfant.science.drawing import DRAWING

__all__ = ["LEVEL_NAMES", "N_ACTIONS", "N_LEVELS", "STOP_ACTION", "MotorConfig", "split_action",
           "level_velocity", "wheel_velocities", "watchdog_expired"]


@dataclass
class MotorConfig:
    """Motor service settings."""

    quick: float = doc("quick wheel angular velocity, rad/s", 4.0)
    slow: float = doc("slow wheel angular velocity, rad/s", 2.0)
    watchdog: float = doc("realtime: stop the wheels after this many seconds without an action",
                          0.25)
    wheel_radius: float = doc("nominal wheel radius, m, as the drawing gives it (for the Twist "
                              "of an export; world_sim's true wheels differ)",
                              DRAWING.wheel_radius)
    wheel_base: float = doc("nominal distance between the wheels, m (the drawing's)",
                            DRAWING.wheel_base)
    clock: str = doc("lockstep or realtime (the watchdog runs only in realtime)", "lockstep")

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if not 0 < self.slow < self.quick <= 50:
            raise ValueError("motor speeds need 0 < slow < quick <= 50 rad/s")
        if self.watchdog <= 0:
            raise ValueError("--watchdog must be positive")
        if self.clock not in ("lockstep", "realtime"):
            raise ValueError(f"--clock must be lockstep or realtime, not {self.clock!r}")


def split_action(action: int) -> tuple[int, int]:
    """Action index i = 5*r + l -> (right level, left level)."""
    return split(action)


def level_velocity(cfg: MotorConfig, level: int) -> float:
    """Wheel angular velocity of a level: qf, sf, st, sb, qb."""
    return (cfg.quick, cfg.slow, 0.0, -cfg.slow, -cfg.quick)[level]


def wheel_velocities(cfg: MotorConfig, action: int) -> tuple[float, float]:
    """(omega_r, omega_l) for an action index."""
    r, l = split_action(action)
    return level_velocity(cfg, r), level_velocity(cfg, l)


def watchdog_expired(last_action_time: float | None, now: float, timeout: float) -> bool:
    """True when no action came for ``timeout`` seconds (or none ever came)."""
    return last_action_time is None or now - last_action_time > timeout
