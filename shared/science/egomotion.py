"""The floor and the robot's own motion as babyhood's flow implies them (§3.1, pmvf).

The averaged pmvf p_i of every action is the floor's image motion under that action. A pinhole
camera tilted down at a plane, moved by a forward step tau and a turn rho per frame, gives each
floor point one image motion; so the 25 fields fix the camera's focal length and tilt and each
action's (tau, rho), up to one scale: lengths here are in camera heights (the camera's height
above the floor is 1). Nothing here reads the simulator's camera or wheels. Pure numpy.

Robot frame: x forward, y to the left, z up, the origin on the floor under the axle centre; the
camera sits ``forward`` camera heights ahead of the axle (learned too: a turn in place moves a
camera ahead of the axle sideways, and that motion's parallax tells how far) and the principal
point is the image centre. ``FloorGeometry`` maps image points to floor points and back, and
carries floor points with the robot's motion: the obstacle memory's odometry and the floor
distance that does not depend on an obstacle's size.
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass

import numpy as np

from roboinfant.messages import npzfile
from roboinfant.science.actions import CAMERA_HEIGHT, CAMERA_WIDTH

FOCALS = np.geomspace(80.0, 800.0, 41)  # px, the coarse search
TILTS = np.radians(np.linspace(5.0, 85.0, 33))
FORWARDS = np.linspace(-0.6, 0.6, 9)  # camera heights ahead of the axle, the coarse search


@dataclass(frozen=True)
class FloorGeometry:
    """The camera's focal length and tilt, and each action's motion per frame (camera
    heights, radians; turn positive to the left), fitted to the pmvfs."""

    focal: float
    tilt: float
    cx: float
    cy: float
    tau: np.ndarray  # (25,) forward motion per frame, camera heights
    rho: np.ndarray  # (25,) turn per frame, rad (left positive)
    rms: float  # px, the fit's residual over all actions and windows
    lag_gain: float = float("nan")  # the wheels' lag per frame babyhood learned (nan: not)
    forward: float = 0.0  # the camera's offset ahead of the axle, camera heights
    reach: float = float("nan")  # the bumper's radius childhood learned, camera heights (nan: not)

    def lag_or(self, drawn: float) -> float:
        """The learned lag share per frame, or the drawing's ``drawn`` where none was learned."""
        return self.lag_gain if math.isfinite(self.lag_gain) else drawn

    def reach_or(self, drawn: float) -> float:
        """The bumper's radius childhood learned (``science.reach``), or the drawing's
        ``drawn`` where none was learned; camera heights."""
        return self.reach if math.isfinite(self.reach) else drawn

    def ray(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Robot-frame directions (..., 3) of the rays through image points."""
        dx = (np.asarray(u, float) - self.cx) / self.focal
        dy = (np.asarray(v, float) - self.cy) / self.focal
        s, c = math.sin(self.tilt), math.cos(self.tilt)
        return np.stack([c - s * dy, -dx, -c * dy - s], axis=-1)

    def floor_point(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Floor (x, y) of image points, robot frame, camera heights; NaN above the horizon."""
        d = self.ray(u, v)
        with np.errstate(divide="ignore", invalid="ignore"):
            t = np.where(d[..., 2] < -1e-6, -1.0 / d[..., 2], np.nan)
        return self.forward + t * d[..., 0], t * d[..., 1]

    def project(self, x: np.ndarray, y: np.ndarray, z: np.ndarray | float = 0.0
                ) -> tuple[np.ndarray, np.ndarray]:
        """Image (u, v) of robot-frame points (camera heights); NaN behind the camera."""
        s, c = math.sin(self.tilt), math.cos(self.tilt)
        x = np.asarray(x, float) - self.forward
        y, z = np.asarray(y, float), np.asarray(z, float) - 1.0
        cam_x, cam_y, cam_z = -y, -(s * x + c * z), c * x - s * z
        with np.errstate(divide="ignore", invalid="ignore"):
            inv = np.where(cam_z > 1e-6, 1.0 / cam_z, np.nan)
        return self.cx + self.focal * cam_x * inv, self.cy + self.focal * cam_y * inv

    def bearing(self, u: np.ndarray) -> np.ndarray:
        """Bearing (rad, left positive) of the vertical plane through image column u at the
        image's centre row."""
        d = self.ray(u, np.full_like(np.asarray(u, float), self.cy))
        return np.arctan2(d[..., 1], d[..., 0])


def carry(x: np.ndarray, y: np.ndarray, tau: float | np.ndarray, rho: float | np.ndarray
          ) -> tuple[np.ndarray, np.ndarray]:
    """Robot-frame points after the robot steps ``tau`` forward and turns ``rho`` (eq. (1)'s
    motion over one frame, midpoint rule): where the same floor points lie from the new pose."""
    half = np.asarray(rho, float) / 2
    px = x - tau * np.cos(half)
    py = y - tau * np.sin(half)
    c, s = np.cos(rho), np.sin(rho)
    return c * px + s * py, -s * px + c * py


def _jacobians(focal: float, tilt: float, cx: float, cy: float, centers: np.ndarray,
               forward: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The image motion per unit forward step and per unit turn at each window (n, 2),
    numerically (small steps), the camera ``forward`` camera heights ahead of the axle."""
    g = FloorGeometry(focal, tilt, cx, cy, np.zeros(1), np.zeros(1), 0.0, forward=forward)
    x, y = g.floor_point(centers[:, 0], centers[:, 1])
    u0, v0 = centers[:, 0], centers[:, 1]
    eps = 1e-4
    xt, yt = carry(x, y, eps, 0.0)
    ut, vt = g.project(xt, yt)
    xr, yr = carry(x, y, 0.0, eps)
    ur, vr = g.project(xr, yr)
    return (np.stack([ut - u0, vt - v0], -1) / eps, np.stack([ur - u0, vr - v0], -1) / eps)


def _fit_motions(pmvf: np.ndarray, jt: np.ndarray, jr: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, float]:
    """Each action's (tau, rho) by least squares over the windows, and the rms residual."""
    if not (np.isfinite(jt).all() and np.isfinite(jr).all()):
        return np.zeros(len(pmvf)), np.zeros(len(pmvf)), float("inf")
    a = np.stack([jt.reshape(-1), jr.reshape(-1)], axis=1)  # (2n, 2)
    b = pmvf.reshape(len(pmvf), -1).T  # (2n, 25)
    sol, *_ = np.linalg.lstsq(a, b, rcond=None)
    res = a @ sol - b
    return sol[0], sol[1], float(np.sqrt((res ** 2).mean()))


def calibrate(pmvf: np.ndarray, centers: np.ndarray, image_size: tuple[int, int]
              ) -> FloorGeometry:
    """The floor geometry that best explains the averaged pmvfs (25, n, 2) at the windows'
    centres (n, 2): a coarse search over focal length, tilt and the camera's offset ahead of the
    axle, each action's motion fitted by least squares, then a finer search round the best."""
    pmvf = np.asarray(pmvf, float).reshape(len(pmvf), -1, 2)
    centers = np.asarray(centers, float).reshape(-1, 2)
    h, w = image_size
    cx, cy = (w - 1) / 2, (h - 1) / 2

    def score(f: float, t: float, d: float = 0.0) -> float:
        jt, jr = _jacobians(f, t, cx, cy, centers, d)
        return _fit_motions(pmvf, jt, jr)[2]

    _, f, t, d = min(((score(f, t, d), f, t, d) for f in FOCALS for t in TILTS
                      for d in FORWARDS), key=lambda r: r[0])
    df, dt = math.log(FOCALS[1] / FOCALS[0]), float(TILTS[1] - TILTS[0])
    dd = float(FORWARDS[1] - FORWARDS[0])
    for _ in range(5):  # refine: a 5 x 5 x 5 grid, shrinking
        fs = f * np.exp(np.linspace(-df, df, 5))
        ts = t + np.linspace(-dt, dt, 5)
        ds = d + np.linspace(-dd, dd, 5)
        _, f, t, d = min(((score(ff, tt, d_), ff, tt, d_) for ff in fs for tt in ts
                          for d_ in ds if 0 < tt < math.pi / 2), key=lambda r: r[0])
        df, dt, dd = df / 2, dt / 2, dd / 2
    jt, jr = _jacobians(f, t, cx, cy, centers, d)
    tau, rho, rms = _fit_motions(pmvf, jt, jr)
    return FloorGeometry(float(f), float(t), cx, cy, tau, rho, rms, forward=float(d))


_FITTED: dict[tuple[str, int, int], FloorGeometry] = {}  # a model file's fit, by its identity


def from_model(path: str) -> FloorGeometry:
    """The floor geometry of a babyhood model file (its pmvf and window centres; the fit made
    once per file and process); ValueError naming the file when it is not one."""
    try:
        st = os.stat(path)
        key = (os.path.realpath(path), st.st_mtime_ns, st.st_size)
    except OSError:
        key = None
    if key is not None and key in _FITTED:
        return _FITTED[key]
    geometry = _from_model(path)
    if key is not None:
        _FITTED[key] = geometry
    return geometry


def _from_model(path: str) -> FloorGeometry:
    z = npzfile.read_arrays(path, ("pmvf", "centers"), "sensorimotor model",
                            optional=("lag_gain",))
    pmvf, centers = z["pmvf"].astype(float), z["centers"].astype(float).reshape(-1, 2)
    if pmvf.ndim != 3 or pmvf.shape[1:] != (len(centers), 2) or not np.isfinite(pmvf).all():
        raise ValueError(f"model {path}: pmvf of shape {pmvf.shape} does not fit its "
                         f"{len(centers)} window centres")
    geometry = calibrate(pmvf, centers, (CAMERA_HEIGHT, CAMERA_WIDTH))
    raw = np.asarray(z["lag_gain"], float).reshape(-1) if "lag_gain" in z else np.zeros(0)
    lag = float(raw[0]) if raw.size == 1 else float("nan")
    if math.isfinite(lag) and 0 < lag <= 1:  # babyhood learned it (else: not said, or bad)
        geometry = dataclasses.replace(geometry, lag_gain=lag)
    return geometry


DEPTHS = np.geomspace(0.3, 12.0, 80)  # camera heights along the floor, the parallax search


def floor_motion(geometry: FloorGeometry, centers: np.ndarray, motions: np.ndarray
                 ) -> np.ndarray:
    """(n, 2) px: how far floor points seen at image ``centers`` (n, 2) move while the robot
    makes ``motions`` ((k, 2) tau, rho per frame), through the learned camera; NaN where the
    ray meets no floor (at or above the horizon, or out of view after)."""
    centers = np.asarray(centers, float).reshape(-1, 2)
    x, y = geometry.floor_point(centers[:, 0], centers[:, 1])
    for tau, rho in np.asarray(motions, float).reshape(-1, 2):
        x, y = carry(x, y, tau, rho)
    u, v = geometry.project(x, y)
    return np.stack([u, v], axis=1) - centers


def parallax_points(geometry: FloorGeometry, centers: np.ndarray, moved: np.ndarray,
                    motions: np.ndarray, min_parallax: float = 0.8, max_error: float = 1.2
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where the points seen at image ``centers`` (n, 2) are, from how far they moved
    (``moved``, (n, 2) px) while the robot made ``motions`` ((k, 2) tau, rho per frame): the
    depth along each ray whose image motion under that egomotion fits best (motion parallax,
    the paper's "enlarging" in one number). Returns robot-frame (x, y) at the end (n, 2), the
    height z (n,), and which points the motion told apart from nearer and farther ones (n,):
    the fit is within ``max_error`` px and worse by ``min_parallax`` px at a depth 30 % nearer
    and 30 % farther."""
    centers = np.asarray(centers, float).reshape(-1, 2)
    target = centers + np.asarray(moved, float).reshape(-1, 2)
    d = geometry.ray(centers[:, 0], centers[:, 1])
    horiz = np.maximum(np.hypot(d[:, 0], d[:, 1]), 1e-9)
    t = DEPTHS[None, :] / horiz[:, None]
    x, y, z = geometry.forward + t * d[:, 0:1], t * d[:, 1:2], 1.0 + t * d[:, 2:3]
    for tau, rho in np.asarray(motions, float).reshape(-1, 2):
        x, y = carry(x, y, tau, rho)
    u, v = geometry.project(x, y, z)
    err = np.hypot(u - target[:, 0:1], v - target[:, 1:2])
    err = np.where(np.isfinite(err), err, np.inf)
    k = np.argmin(err, axis=1)
    rows = np.arange(len(centers))
    best = err[rows, k]
    step = int(round(np.log(1.3) / np.log(DEPTHS[1] / DEPTHS[0])))
    near = err[rows, np.maximum(k - step, 0)] - best
    far = err[rows, np.minimum(k + step, len(DEPTHS) - 1)] - best
    inside = (k >= step) & (k < len(DEPTHS) - step)
    ok = (best <= max_error) & inside & (near >= min_parallax) & (far >= min_parallax) & (
        z[rows, k] >= -0.05)
    return np.stack([x[rows, k], y[rows, k]], axis=1), z[rows, k], ok


def pack(geometry: FloorGeometry) -> np.ndarray:
    """The geometry as one array (a policy file's ``floor``): focal, tilt, cx, cy, rms, the 25
    forward steps, the 25 turns, the learned lag (nan: none), the camera's offset ahead of the
    axle, then the bumper's learned reach (nan: none)."""
    g = geometry
    return np.concatenate([[g.focal, g.tilt, g.cx, g.cy, g.rms], g.tau, g.rho,
                           [g.lag_gain, g.forward, g.reach]]).astype(float)


def unpack(values: np.ndarray) -> FloorGeometry:
    """The geometry of ``pack``'s array; ValueError naming what is wrong."""
    v = np.asarray(values, float).reshape(-1)
    if v.shape not in ((55,), (56,), (57,), (58,)) or not np.isfinite(v[:55]).all():
        raise ValueError(f"floor geometry of {v.size} numbers, wants 55 finite (and a lag, "
                         "the camera's offset and the bumper's reach)")
    if not (v[0] > 0 and 0 < v[1] < math.pi / 2):
        raise ValueError(f"floor geometry with focal {v[0]:g} px and tilt {v[1]:g} rad")
    lag = float(v[55]) if v.size >= 56 else float("nan")  # older files: no learned lag
    if math.isfinite(lag) and not 0 < lag <= 1:
        raise ValueError(f"floor geometry with a lag share of {lag:g} per frame")
    forward = float(v[56]) if v.size >= 57 else 0.0  # older files: over the axle
    if not (math.isfinite(forward) and abs(forward) <= 2.0):
        raise ValueError(f"floor geometry with the camera {forward:g} camera heights ahead "
                         "of the axle")
    reach = float(v[57]) if v.size == 58 else float("nan")  # older files: the drawing's
    if math.isfinite(reach) and not 0 < reach <= 5.0:
        raise ValueError(f"floor geometry with a bumper reaching {reach:g} camera heights")
    return FloorGeometry(float(v[0]), float(v[1]), float(v[2]), float(v[3]), v[5:30].copy(),
                         v[30:55].copy(), float(v[4]), lag, forward, reach)
