"""The action space, the camera's size and the size thresholds, defined once for every service.

Each wheel has five levels (§2(b)): quick forward, slow forward, stop, slow backward, quick
backward. Action index ``i = 5·r + l`` with ``r`` the right wheel's level and ``l`` the left's, as
in the paper's boxes (§3.1). Only the motor knows what a level does to a wheel.
"""

from __future__ import annotations

LEVEL_NAMES = ("quick forward", "slow forward", "stop", "slow backward", "quick backward")
LEVEL_SHORT = ("qf", "sf", "st", "sb", "qb")
N_LEVELS = len(LEVEL_NAMES)
N_ACTIONS = N_LEVELS * N_LEVELS  # 25 boxes of the action space
STOP_LEVEL = 2


def index(right_level: int, left_level: int) -> int:
    """Action index of a (right, left) pair of wheel levels: 5·r + l."""
    if not (0 <= right_level < N_LEVELS and 0 <= left_level < N_LEVELS):
        raise ValueError(f"wheel levels ({right_level}, {left_level}) outside 0..{N_LEVELS - 1}")
    return N_LEVELS * right_level + left_level


def split(action: int) -> tuple[int, int]:
    """(right level, left level) of an action index."""
    if not 0 <= action < N_ACTIONS:
        raise ValueError(f"action {action} outside 0..{N_ACTIONS - 1}")
    return divmod(action, N_LEVELS)


def label(action: int) -> str:
    """A short name of an action: its index and wheel levels, e.g. ``"12 st/st"`` (r/l)."""
    r, l = split(action)
    return f"{action} {LEVEL_SHORT[r]}/{LEVEL_SHORT[l]}"


STOP_ACTION = index(STOP_LEVEL, STOP_LEVEL)  # 12: both wheels stopped

# The camera (world_sim renders this size; the tracker and the state spaces assume it).
CAMERA_WIDTH = 320
CAMERA_HEIGHT = 240

# Apparent-size thresholds of the state spaces (§4.2.2), px: below SMALL is far, above LARGE near.
TARGET_SMALL_PX = 40.0
TARGET_LARGE_PX = 55.0
OBSTACLE_SMALL_PX = 35.0  # obstacle candidate box width, as the detector reports it
OBSTACLE_LARGE_PX = 60.0
