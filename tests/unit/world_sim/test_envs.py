"""Environments: every preset loads and validates; a file is read as TOML or JSON; an
impossible room (the robot or the ball inside an obstacle, overlapping obstacles, off the
floor, paths that collide) is one ValueError naming the environment and the fault."""

import json

import pytest

from roboinfant.world_sim import envs
from roboinfant.world_sim.envs import Obstacle, check_layout


def test_every_preset_loads_and_a_file_is_read_as_toml_or_json(tmp_path):
    for name in envs.PRESETS:
        assert envs.load(name).name == name
    toml = tmp_path / "room.toml"
    toml.write_text("target = 'still'\n")
    assert envs.load(str(toml)).name == "room"  # named after its file
    js = tmp_path / "room2.json"
    js.write_text(json.dumps({"name": "mine", "target": "still"}))
    assert envs.load(str(js)).name == "mine"
    for bad, words in (("nothing-like-it", "no environment preset or file"),):
        with pytest.raises(ValueError, match=words):
            envs.load(bad)
    broken = tmp_path / "broken.toml"
    broken.write_text("target = ")
    with pytest.raises(ValueError, match="environment file .*broken.toml"):
        envs.load(str(broken))
    listed = tmp_path / "list.json"
    listed.write_text("[1, 2]")
    with pytest.raises(ValueError, match="not a table"):
        envs.load(str(listed))


@pytest.mark.parametrize("obstacles, start, ball, words", [
    ((Obstacle(0.5, 0.0, 0.1, 0.3),), (0.5, 0.0, 0.0), None, "inside obstacle 0"),
    ((Obstacle(0.5, 0.0, 0.1, 0.3), Obstacle(0.55, 0.0, 0.1, 0.3)), (0.0, 0.0, 0.0), None,
     "obstacles 0 and 1 overlap"),
    ((Obstacle(0.5, 0.0, 0.1, 0.3),), (0.0, 0.0, 0.0), (0.5, 0.05), "the ball at"),
    ((), (2000.0, 0.0, 0.0), None, "off the floor"),
])
def test_an_impossible_room_names_itself_and_its_fault(obstacles, start, ball, words):
    with pytest.raises(ValueError, match="environment room") as err:
        check_layout("room", obstacles, start, ball, 0.05)
    assert words in str(err.value)


def test_a_possible_room_passes():
    check_layout("room", (Obstacle(0.6, 0.3, 0.05, 0.3),), (0.0, 0.0, 0.0), (0.8, -0.2), 0.05)
