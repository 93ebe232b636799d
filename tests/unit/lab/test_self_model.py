"""The robot's model of itself: the trainers' geometric worlds move as babyhood learned the body
moves (each action's step and turn, the lag, the camera), on today's body and on another; the
drawing where no model is given; an evaluation's world and the planner's are the room's truth."""

import math

import numpy as np
import pytest

from roboinfant.lab import childhood, self_model
from roboinfant.lab.babble_model import babble_model
from roboinfant.lab.geometric_youth import geometric_youth
from roboinfant.learner import babyhood
from roboinfant.learner.pursuit import PursuitConfig
from roboinfant.science import egomotion
from roboinfant.science.drawing import DRAWING
from roboinfant.world_sim import envs, physics
from roboinfant.world_sim.body import Body
from roboinfant.world_sim.geometric import WorldBody

# another body: wheels 13 % and 8 % off, a wider base, a longer lens and a flatter camera
# (the camera's height as drawn: the learned motion is in camera heights)
OTHER = 'name = "other"\n[body]\nradius_right = 0.0345\nradius_left = 0.0268\n' \
        'wheel_base = 0.44\nfocal_px = 230\ncamera_tilt_deg = 36\ncamera_forward = 0.04\n'


def _errors(body: WorldBody, truth: WorldBody) -> tuple[float, float]:
    return self_model.motion_error(body, truth)


@pytest.fixture(scope="module", params=["today", "other"])
def fitted(request, tmp_path_factory):
    """(the model file of 2500 frames of babbling on the body, that body's truth)."""
    d = tmp_path_factory.mktemp(request.param)
    env = "empty"
    if request.param == "other":
        env = str(d / "other.toml")
        open(env, "w").write(OTHER)
    model, centers, shape = babble_model(2500, seed=1, env=env)
    path = str(d / "sensorimotor.npz")
    babyhood.save(model, path, centers, shape)
    truth = WorldBody.truth(envs.load(env).body, childhood.wheel_table(), env)
    return path, truth


def test_the_learned_body_moves_and_sees_as_the_body_babyhood_saw(fitted):
    path, truth = fitted
    body = self_model.of_model(path)
    assert body.source.startswith("babyhood's model")
    ev, ew = _errors(body, truth)
    assert ev <= 0.05 and ew <= 0.05, (ev, ew)  # each action's step and turn per frame
    # the focal length within 6 % (3 % before the camera's offset ahead of the axle was learned
    # too: the two trade a little on real flow), the offset within 2 cm, the tilt within 1 deg
    # (0.1 deg on both bodies here, against 0.9 before on today's)
    assert abs(body.camera.focal - truth.camera.focal) <= 0.06 * truth.camera.focal
    assert abs(math.degrees(body.camera.tilt - truth.camera.tilt)) <= 1.0
    assert abs(body.camera.forward - truth.camera.forward) <= 0.02
    assert body.camera.height_m == DRAWING.camera_height  # the unit: the drawn height
    if truth.params != Body().params():  # on another body it is not the drawing's
        dv, dw = _errors(self_model.drawn(), truth)
        assert max(dv, dw) > 0.08, (dv, dw)
        assert abs(self_model.drawn().camera.focal - truth.camera.focal) > 20


def test_the_learned_lag_is_the_worlds_lag_and_the_drawing_stands_in_without_one():
    g = egomotion.FloorGeometry(200.0, 0.7, 159.5, 119.5, np.zeros(25), np.zeros(25), 0.0,
                                lag_gain=0.3)
    body = self_model.learned(g)
    assert physics.lag_gain(body.params, 1 / 30) == pytest.approx(0.3)
    unlearned = self_model.learned(egomotion.FloorGeometry(200.0, 0.7, 159.5, 119.5,
                                                           np.zeros(25), np.zeros(25), 0.0))
    assert physics.lag_gain(unlearned.params, 1 / 30) == pytest.approx(DRAWING.lag_share)
    drawn = self_model.of_model(None)
    assert drawn.source == "the designer's drawing"
    assert drawn.params.radius_r == drawn.params.radius_l == DRAWING.wheel_radius
    assert drawn.camera.focal == DRAWING.focal_px
    with pytest.raises(ValueError, match="nothing.npz"):
        self_model.of_model("nothing.npz")


def test_the_trainers_worlds_move_by_the_model_and_the_evaluations_by_the_truth(
        fitted, tmp_path, monkeypatch):
    """Pursuit's, obstacle tracking's and the detour's training worlds are the learned body's;
    an evaluation's world and the planner's, the room's true body (here today's or the
    other's, as the environment file says)."""
    path, truth = fitted
    learned = self_model.of_model(path)
    from roboinfant.lab import childhood_runs, pursuit_training
    seen = []

    def spy(cfg, make, progress=None, visits=None):
        seen.append(make(1))
        raise StopIteration  # the world is what the test wanted; no training
    monkeypatch.setattr(pursuit_training, "timed_train", spy)
    monkeypatch.setattr(pursuit_training, "train", spy)
    with pytest.raises(StopIteration):
        childhood_runs.train_pursuit(PursuitConfig(total_steps=1000), "target",
                                     str(tmp_path / "p.npz"), model=path)
    from roboinfant.lab import youth_runs
    with pytest.raises(StopIteration):
        youth_runs.train_avoid(PursuitConfig(total_steps=1000), path, _pursuit(tmp_path),
                               str(tmp_path / "y.npz"))
    for world in seen:
        w = getattr(world, "world", world)
        assert (w.params, w.camera) == (learned.params, learned.camera)
        assert np.array_equal(w.wheel_table, learned.wheel_table)
    env = "youth" if truth.params == Body().params() else _with_body(tmp_path, "youth")
    room = geometric_youth(env)([0])
    assert (room.params, room.camera) == (truth.params, truth.camera)
    pursuit_world = childhood.geometric_maker(PursuitConfig(), "target")(1)
    assert pursuit_world.params == Body().params()  # the target room's body: today's


def _pursuit(tmp_path) -> str:
    from roboinfant.learner import policy_file, pursuit
    path = str(tmp_path / "pursuit.npz")
    policy_file.save_policy(path, np.zeros((pursuit.N_STATES, 25)), PursuitConfig(),
                            pursuit.Curve([1], [0.0], [0]))
    return path


def _with_body(tmp_path, preset: str) -> str:
    env = envs.load(preset)
    import dataclasses
    other = envs.load(str(tmp_path / "o.toml")) if (tmp_path / "o.toml").is_file() else None
    if other is None:
        (tmp_path / "o.toml").write_text(OTHER)
        other = envs.load(str(tmp_path / "o.toml"))
    path = tmp_path / f"{preset}-other.toml"
    path.write_text(envs.to_toml(dataclasses.replace(env, body=other.body)))
    return str(path)
