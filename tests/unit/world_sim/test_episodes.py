"""world_sim's episodes without a bus: each cause said once, the parents' own episode ending,
the parents hearing how their episode went, and the world a reset request asks for."""

import numpy as np
import pytest

from roboinfant.messages import msgs
from roboinfant.world_sim import envs
from roboinfant.world_sim.core import World
from roboinfant.world_sim.episodes import Episode, parents_of, requested, start_of


def test_each_cause_is_said_once_in_the_frame_it_happened():
    ep = Episode(pointing=True)
    first = ep.causes(touched=False, collisions=0)
    assert (first.pointed, first.contact, first.collision) == (True, False, False)
    hit = ep.causes(touched=False, collisions=1)
    assert (hit.pointed, hit.contact, hit.collision) == (False, False, True)
    assert not ep.causes(touched=False, collisions=1).collision  # the same collision
    assert ep.causes(touched=True, collisions=1).contact
    assert not ep.causes(touched=True, collisions=1).contact  # still touching: said once
    assert not ep.causes(touched=False, collisions=1).contact and ep.touched


def test_the_parents_own_episode_ends_at_contact_or_after_its_frames():
    ep = Episode(first_frame=10)
    assert not ep.over("", 10_000, 50)  # no parents on their own: never
    assert not ep.over("lem", 59, 50) and ep.over("lem", 60, 50)
    ep.causes(touched=True, collisions=0)
    assert ep.over("lem", 11, 50)


def test_the_next_episode_tells_the_parents_how_theirs_went_and_starts_afresh():
    world = World(envs.load("target"), seed=0)
    parents = parents_of("lem", None, world.camera, world.env.target_radius, seed=0)
    heard = []
    parents.ended = heard.append  # what the parents are told
    ep = Episode(number=3, parents=parents, theirs=True)
    ep.causes(touched=True, collisions=2)
    nxt = ep.next(first_frame=120, parents=None, theirs=False, has_target=True)
    assert heard == [True]
    assert (nxt.number, nxt.first_frame, nxt.touched, nxt.collisions, nxt.pointing) == (
        4, 120, False, 0, True)
    assert Episode(parents=parents, theirs=False).next(0, None, False, False) and heard == [True]
    assert parents_of("lem", parents, world.camera, 0.1, 0) is parents  # the same curriculum
    assert parents_of("whole", parents, world.camera, 0.1, 0) is not parents
    pose, ball = start_of(parents)
    assert pose == (0.0, 0.0, 0.0) and np.hypot(*ball) > 0


def ask(**fields) -> msgs.ResetRequest:
    return msgs.ResetRequest(t=0.0, seq=0, frame_seq=-1, **fields)


def test_a_reset_request_gives_its_world_or_a_reason():
    world = World(envs.load("target"), seed=0)
    d, b = 0.8, 0.2
    new, parents, env = requested(ask(start=np.array([d, b])), world, None, 0,
                                  0.1)
    assert env.name == "target" and parents is None
    assert np.allclose(new.state.target, (d * np.cos(b), d * np.sin(b)))
    _, chosen, _ = requested(ask(parents="lem"), world, None, 0, 0.1)
    assert chosen is not None and chosen.lem
    for bad, why in ((ask(start=np.array([1.0])), "distance and bearing"),
                     (ask(pose=np.array([0.0, 0.0])), "three numbers"),
                     (ask(target=np.array([1.0])), "two numbers"),
                     (ask(env="no-such-env"), "no-such-env"),
                     (ask(env="empty", parents="lem"), "no ball")):
        with pytest.raises(ValueError, match=why):
            requested(bad, world, None, 0, 0.1)
