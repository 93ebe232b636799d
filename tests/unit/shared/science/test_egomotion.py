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


@pytest.mark.parametrize("forward", [0.0, 0.115, 0.3, -0.2])
def test_calibration_finds_the_cameras_offset_ahead_of_the_axle(forward):
    """pmvfs of a camera ``forward`` camera heights ahead of the axle (each action's step and
    turn through eq. (1)'s motion, 0.05 px of noise): the fit recovers the offset within 0.02
    camera heights, and with it the tilt within 0.2 deg and the focal length within 1 %
    (left out, an offset of 0.115 biased the tilt by 2 deg and the focal length by 7 %)."""
    gx, gy = np.meshgrid(np.linspace(30, 290, 7), np.linspace(130, 225, 7))
    centers = np.stack([gx.ravel(), gy.ravel()], 1)
    tau = np.repeat(np.linspace(-0.05, 0.08, 5), 5)
    rho = np.tile(np.linspace(-0.06, 0.06, 5), 5)
    tilt = math.radians(42)
    jt, jr = egomotion._jacobians(200.0, tilt, 159.5, 119.5, centers, forward)
    noise = np.random.default_rng(0).normal(0, 0.05, (25, 49, 2))
    pmvf = tau[:, None, None] * jt[None] + rho[:, None, None] * jr[None] + noise
    g = egomotion.calibrate(pmvf, centers, (240, 320))
    assert abs(g.forward - forward) < 0.02, g.forward
    assert abs(math.degrees(g.tilt - tilt)) < 0.2 and abs(g.focal / 200 - 1) < 0.01
    assert np.allclose(g.tau, tau, atol=2e-3) and np.allclose(g.rho, rho, atol=2e-3)
    # its floor points are the robot's (from the axle), its projection the camera's
    x, y = g.floor_point(np.array([160.0]), np.array([200.0]))
    uu, vv = g.project(x, y)
    assert np.allclose([uu[0], vv[0]], [160.0, 200.0])
    assert egomotion.unpack(egomotion.pack(g)).forward == pytest.approx(g.forward)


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


def test_the_bumpers_learned_reach_rides_with_the_geometry(geometry):
    """A packed floor keeps childhood's reach (58 numbers); an older one (57) has none, and the
    drawing's stands; a reach outside (0, 5] camera heights is refused."""
    import dataclasses
    g = dataclasses.replace(geometry, reach=0.79)
    back = egomotion.unpack(egomotion.pack(g))
    assert back.reach == 0.79 and back.reach_or(0.84) == 0.79
    old = egomotion.unpack(egomotion.pack(g)[:57])
    assert np.isnan(old.reach) and old.reach_or(0.84) == 0.84 and old.forward == g.forward
    bad = egomotion.pack(g)
    bad[57] = 7.0
    with pytest.raises(ValueError, match="bumper reaching 7"):
        egomotion.unpack(bad)


def test_the_floors_motion_is_where_parallax_puts_the_floor(geometry):
    """floor_motion: a floor point's image motion under the robot's own motion; parallax on
    that motion puts the point back on the floor (height 0), and a ray above the horizon has
    none."""
    centers = np.array([[60.0, 200.0], [160.0, 150.0], [260.0, 120.0], [160.0, -300.0]])
    motions = np.array([[0.012, 0.004]] * 6)
    moved = egomotion.floor_motion(geometry, centers, motions)
    assert np.isnan(moved[3]).all()  # above the horizon: no floor
    assert np.isfinite(moved[:3]).all() and (moved[:3, 1] > 0).all()  # ahead: it moves down
    _, z, ok = egomotion.parallax_points(geometry, centers[:3], moved[:3], motions)
    assert np.abs(z[ok]).max() < 0.05 and ok.any()
