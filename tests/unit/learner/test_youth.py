"""Youth counted as a user counts it, and the coordination doing real work in seeded rooms."""

import numpy as np
import pytest

from roboinfant.lab.geometric_youth import GeometricYouth, geometric_youth
from roboinfant.learner import youth
from roboinfant.science import egomotion


def test_a_success_is_a_contact_in_an_episode_with_no_collision():
    o = youth.Outcome(contact=np.array([True, True, False, False]),
                      collided=np.array([False, True, True, False]),
                      steps=np.array([100, 200, 900, 900]), avoid_share=0.0, paths=[])
    assert o.success.tolist() == [True, False, False, False]
    assert o.median_frames() == 100
    assert np.isnan(youth.Outcome(np.zeros(1, bool), np.zeros(1, bool), np.zeros(1), 0.0,
                                  []).median_frames())


@pytest.fixture(scope="module")
def outcomes(youth_policy_file, sensorimotor_file):
    policy = youth.load(youth_policy_file)
    geometry = egomotion.from_model(sensorimotor_file)
    rooms = geometric_youth("youth")
    seeds = list(range(100, 116))
    return {mode: youth.run(GeometricYouth(rooms(seeds), geometry), policy, mode, 900, 0)
            for mode in ("youth", "pursuit", "paper")}


def test_the_coordinated_robot_goes_round_where_pursuit_alone_collides(outcomes):
    y, p = outcomes["youth"], outcomes["pursuit"]
    assert 0.1 < y.avoid_share  # avoidance really takes control
    assert y.collided.mean() <= p.collided.mean() - 0.5
    assert y.success.mean() >= p.success.mean() + 0.4
    assert y.success.mean() >= outcomes["paper"].success.mean() + 0.2
    # the paper's rule steers too: its avoidance takes control and spares some collisions (3 of
    # these 16 rooms since the trainers' self-model learned the camera's offset, 4 before)
    assert outcomes["paper"].avoid_share > 0.1
    assert outcomes["paper"].collided.mean() <= p.collided.mean() - 0.15
    assert all(len(a) == len(q) for a, q in zip(y.active, y.paths, strict=True))
    assert any(any(a) for a in y.active) and len(y.remembered[0]) > 0


def test_gates_narrower_than_the_robot_are_gone_round(youth_policy_file, sensorimotor_file):
    """Development rooms of today's body where the blocker and a second obstacle leave a gap
    narrower than the robot (0.20-0.40 m against its 0.42 m; ``detour.walls``): the robot went
    round the blocker into the gap and stood there to the room's end, in all four with this
    policy. It now goes round both, in every one of them, without a collision."""
    from roboinfant.world_sim import envs, layouts
    policy = youth.load(youth_policy_file)
    geometry = egomotion.from_model(sensorimotor_file)
    seeds = [101, 158, 188, 193]
    env = envs.load("youth")
    for s in seeds:  # each a gate: two obstacles less than the robot's width apart
        obs = layouts.draw(env, s).obstacles
        gaps = [np.hypot(a.x - b.x, a.y - b.y) - a.radius - b.radius
                for i, a in enumerate(obs) for b in obs[i + 1:]]
        assert min(gaps) < 0.42, s
    o = youth.run(GeometricYouth(geometric_youth("youth")(seeds), geometry), policy, "youth",
                  900, 0)
    assert o.success.all(), (o.steps, o.contact, o.collided)
