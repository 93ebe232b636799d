"""The floor geometry babyhood's pmvfs imply: checked against the renderer's camera and the
simulator's true wheels (the test may read the truth; the robot never does)."""

import math

import numpy as np
import pytest

from roboinfant.lab import childhood
from roboinfant.science import egomotion
from roboinfant.world_sim.camera import Camera
from roboinfant.world_sim.physics import TrueParams


@pytest.fixture(scope="module")
def geometry(sensorimotor_file):
    return egomotion.from_model(sensorimotor_file)


def test_calibration_finds_the_camera_and_each_actions_motion(geometry):
    cam, p = Camera(), TrueParams()
    assert abs(geometry.focal / cam.focal - 1) < 0.05
    assert abs(geometry.tilt - cam.tilt) < math.radians(2)
    table = childhood.wheel_table()
    v = p.radius_r / 2 * table[:, 0] + p.radius_l / 2 * table[:, 1]  # eq. (1)
    w = p.radius_r / p.wheel_base * table[:, 0] - p.radius_l / p.wheel_base * table[:, 1]
    dt = 1 / 30
    fast = np.abs(v) > 0.05
    assert np.allclose(geometry.tau[fast] * cam.height_m / dt, v[fast], rtol=0.08)
    turns = np.abs(w) > 0.2
    assert np.allclose(geometry.rho[turns] / dt, w[turns], rtol=0.1)
    assert geometry.rms < 0.5


def test_floor_points_and_projection_invert_each_other(geometry):
    u, v = np.array([10.0, 160.0, 300.0]), np.array([230.0, 120.0, 60.0])
    x, y = geometry.floor_point(u, v)
    assert (x > 0).all()
    uu, vv = geometry.project(x, y)
    assert np.allclose(uu, u) and np.allclose(vv, v)
    x, _ = geometry.floor_point(np.array(160.0), np.array(-500.0))  # above the horizon
    assert np.isnan(x)


def test_parallax_finds_a_points_depth_from_its_motion(geometry):
    # points up obstacles 1.5 and 2 camera heights ahead, the robot driving forward
    pts = np.array([[1.5, 0.3, 0.4], [2.0, -0.5, 0.2]])
    motions = np.tile([geometry.tau[0], 0.0], (6, 1))
    u0, v0 = geometry.project(pts[:, 0], pts[:, 1], pts[:, 2])
    x, y = pts[:, 0].copy(), pts[:, 1].copy()
    for tau, rho in motions:
        x, y = egomotion.carry(x, y, tau, rho)
    u1, v1 = geometry.project(x, y, pts[:, 2])
    xy, z, ok = egomotion.parallax_points(geometry, np.c_[u0, v0], np.c_[u1 - u0, v1 - v0],
                                          motions)
    assert ok.all()
    assert np.allclose(xy, np.c_[x, y], rtol=0.06) and np.allclose(z, pts[:, 2], atol=0.1)
    _, _, ok = egomotion.parallax_points(geometry, np.c_[u0, v0], np.zeros((2, 2)),
                                         np.zeros((6, 2)))
    assert not ok.any()  # standing still tells no depth


def test_geometry_packs_and_refuses_bad_arrays(geometry):
    again = egomotion.unpack(egomotion.pack(geometry))
    assert again.focal == geometry.focal and np.array_equal(again.tau, geometry.tau)
    with pytest.raises(ValueError, match="55"):
        egomotion.unpack(np.zeros(3))
    bad = egomotion.pack(geometry)
    bad[1] = 3.0
    with pytest.raises(ValueError, match="tilt"):
        egomotion.unpack(bad)


def test_the_learned_lag_rides_with_the_geometry(sensorimotor_file, tmp_path):
    """A model file's lag_gain (babyhood's learned lag) is the geometry's; the policy file's
    packed floor keeps it; an older packed floor (55 numbers) and a model without one have
    none; a lag outside (0, 1] is refused."""
    import dataclasses

    import numpy as np
    import pytest

    from roboinfant.science import egomotion
    with np.load(sensorimotor_file) as z:
        parts = {k: z[k] for k in z.files if k != "lag_gain"}
    np.savez(tmp_path / "with.npz", **parts, lag_gain=np.array(0.31))
    np.savez(tmp_path / "without.npz", **parts)
    g = egomotion.from_model(str(tmp_path / "with.npz"))
    assert g.lag_gain == 0.31 and g.lag_or(0.45) == 0.31
    bare = egomotion.from_model(str(tmp_path / "without.npz"))
    assert np.isnan(bare.lag_gain) and bare.lag_or(0.45) == 0.45
    back = egomotion.unpack(egomotion.pack(g))
    assert back.lag_gain == 0.31 and np.allclose(back.tau, g.tau)
    assert np.isnan(egomotion.unpack(egomotion.pack(g)[:55]).lag_gain)
    with pytest.raises(ValueError, match="lag share of 1.5"):
        egomotion.unpack(egomotion.pack(dataclasses.replace(g, lag_gain=1.5)))
