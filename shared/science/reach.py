"""How far the robot's bumper reaches, learned from its first contacts with the ball (childhood).

Floor distances are learned in camera heights (babyhood), so the bumper's radius in that unit
is the drawn radius over the camera's true height, which the robot is never told: a camera 8 %
higher than drawn makes the drawing's bumper 8 % too large in camera heights, a lower one too
small. The contact sensor says when the bumper meets the ball; the ball's image in that frame
says how far its centre is and how large it is. The reach is where the bumper meets the ball:
the centre's distance less the ball's radius, the median over the contacts. Pure numpy.
"""

from __future__ import annotations

import numpy as np

from roboinfant.science.egomotion import FloorGeometry

MIN_CONTACTS = 3  # fewer contacts seen in view teach nothing (the drawing's reach stands)
PLAUSIBLE = (0.2, 3.0)  # camera heights: a reach outside this is a misreading, not a body


def ball_sighting(geometry: FloorGeometry, x: float, y: float, size: float
                  ) -> tuple[np.ndarray, float]:
    """The ball's floor centre (x, y) and radius, camera heights, from the target routine's
    image centre and diameter (px), as a sphere resting on the floor: its centre lies on the
    ray through the image centre, at the height of its radius, and its radius over its distance
    from the camera is the sine of the half-angle its image spans. NaN for a ray at or above
    the horizon."""
    d = geometry.ray(np.array(float(x)), np.array(float(y)))
    norm = float(np.linalg.norm(d))
    if not (np.isfinite(d).all() and d[2] < -1e-6 and size > 0):
        return np.array([np.nan, np.nan]), float("nan")
    k = norm * np.sin(np.arctan(size / 2 / geometry.focal)) / -d[2]
    radius = k / (1 + k)  # on the floor: 1 + t * dz = radius, radius = t * |d| * sin(half)
    t = (1 - radius) / -d[2]
    return np.array([geometry.forward + t * d[0], t * d[1]]), float(radius)


def bumper_reach(geometry: FloorGeometry, seen: np.ndarray) -> tuple[float, int]:
    """(reach, contacts used): the bumper's radius in camera heights from the ball's image at
    each contact, ``seen`` (k, 3) of image centre x, y and diameter (px); NaN with fewer than
    ``MIN_CONTACTS`` readable contacts or a median outside ``PLAUSIBLE``."""
    rows = np.asarray(seen, float).reshape(-1, 3)
    reaches = []
    for x, y, size in rows:
        if not (np.isfinite([x, y, size]).all() and size > 0):
            continue
        centre, r = ball_sighting(geometry, x, y, size)
        if np.isfinite(centre).all() and np.isfinite(r):
            reaches.append(float(np.hypot(*centre)) - r)
    if len(reaches) < MIN_CONTACTS:
        return float("nan"), len(reaches)
    reach = float(np.median(reaches))
    if not PLAUSIBLE[0] <= reach <= PLAUSIBLE[1]:
        return float("nan"), len(reaches)
    return reach, len(reaches)
