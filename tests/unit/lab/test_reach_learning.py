"""Childhood learns how far its bumper reaches from its contacts with the ball through the camera
(``science.reach``), on today's body and on one whose camera stands higher than drawn; the
pursuit file carries it, and ``train avoid`` packs it with the youth policy's geometry, which the
detour reads."""

import dataclasses

import numpy as np
import pytest

from roboinfant.lab import childhood_runs
from roboinfant.lab.babble_model import babble_model
from roboinfant.learner import babyhood, policy_file, youth
from roboinfant.science.drawing import DRAWING
from roboinfant.world_sim import envs, physics

# a camera 12 % higher than drawn and tilted further down: the drawing's bumper, 0.84 camera
# heights, is 12 % too large on it
TALL = 'name = "tall"\ntarget = "still"\n[body]\ncamera_height = 0.28\ncamera_tilt_deg = 44\n'


@pytest.fixture(scope="module", params=["today", "tall"])
def body(request, tmp_path_factory, sensorimotor_file):
    """(its target environment, its babyhood model)."""
    if request.param == "today":
        return "target", sensorimotor_file
    d = tmp_path_factory.mktemp("tall")
    env = str(d / "tall.toml")
    open(env, "w").write(TALL)
    model, centers, shape = babble_model(2500, seed=1, env=env)
    path = str(d / "sensorimotor.npz")
    babyhood.save(model, path, centers, shape)
    return env, path


def test_the_bumpers_reach_is_learned_from_contacts_on_two_bodies(body, youth_policy_file):
    env, model = body
    policy = youth.load(youth_policy_file)
    reach, contacts = childhood_runs.learn_reach(policy.q_pursuit, policy.pursuit_cfg, model,
                                                 env, 8, 7000)
    truth = physics.ROBOT_RADIUS / envs.load(env).body.camera_height
    assert contacts >= 6  # most of the 8 pursuits end in a contact with the ball in view
    assert reach == pytest.approx(truth, rel=0.08), (reach, truth)
    if truth < 0.9 * DRAWING.footprint:  # nearer the truth than the drawing is
        assert abs(reach - truth) < abs(DRAWING.footprint - truth) / 2


def test_the_reach_rides_in_the_pursuit_file_and_into_the_youth_policy(tmp_path,
                                                                      youth_policy_file,
                                                                      sensorimotor_file):
    from roboinfant.lab import youth_runs
    from roboinfant.learner import avoid, pursuit
    policy = youth.load(youth_policy_file)
    path = str(tmp_path / "pursuit.npz")
    policy_file.save_policy(path, policy.q_pursuit, policy.pursuit_cfg, pursuit.Curve(), 0.77)
    assert policy_file.load_reach(path) == 0.77
    out = str(tmp_path / "youth.npz")
    cfg = avoid.tracking_config(total_steps=20_000, eval_every=10_000)
    youth_runs.train_avoid(cfg, sensorimotor_file, path, out)
    assert youth.load(out).geometry.reach == 0.77
    bare = str(tmp_path / "bare.npz")  # a file of before: no reach, the drawing's stands
    np.savez(bare, **{k: v for k, v in np.load(path).items() if k != "reach"})
    assert np.isnan(policy_file.load_reach(bare))
    bad = str(tmp_path / "bad.npz")
    policy_file.save_policy(bad, policy.q_pursuit, policy.pursuit_cfg, pursuit.Curve(), 9.0)
    with pytest.raises(ValueError, match="bad.npz: a bumper reach of"):
        policy_file.load_reach(bad)
    with pytest.raises(ValueError, match="--pursuit .*bumper reach"):
        youth_runs.train_avoid(cfg, sensorimotor_file, bad, out)


def test_the_detour_and_youth_run_read_the_policys_learned_reach(youth_policy_file):
    """The detour's footprint is the geometry's learned reach, else the drawing's; youth.run
    hands the detour the policy's geometry (as the youth service does), not the world's."""
    from roboinfant.lab.geometric_youth import GeometricYouth, geometric_youth
    from roboinfant.learner.detour import Detour, DetourConfig
    policy = youth.load(youth_policy_file)
    g = policy.geometry
    assert Detour(DetourConfig(), dataclasses.replace(g, reach=0.6)).footprint == 0.6
    assert Detour(DetourConfig(), g).footprint == DRAWING.footprint  # none learned
    rooms = geometric_youth("youth")
    wide = dataclasses.replace(policy, geometry=dataclasses.replace(g, reach=1.6))
    seeds = list(range(100, 104))
    a = youth.run(GeometricYouth(rooms(seeds), g), policy, "youth", 300, seed=0)
    b = youth.run(GeometricYouth(rooms(seeds), g), wide, "youth", 300, seed=0)
    assert b.contact.sum() < a.contact.sum()  # a bumper twice as wide finds no way through
