"""Environments: every preset loads and validates; a file is read as TOML or JSON; an
impossible room (the robot or the ball inside an obstacle, overlapping obstacles, off the
floor, paths that collide) is one ValueError naming the environment and the fault."""

import json

import pytest

from roboinfant.world_sim import envs
from roboinfant.world_sim.core import World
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


def test_environment_files(tmp_path):
    p = tmp_path / "room.toml"
    p.write_text('sensor_noise = 1.0\nstart_pose = [1, 2, 0.5]\n')
    env = envs.load(str(p))
    assert env.name == "room" and env.start_pose == (1.0, 2.0, 0.5)
    p.write_text("bogus = 1\n")
    with pytest.raises(ValueError, match="unknown environment fields: bogus"):
        envs.load(str(p))
    with pytest.raises(ValueError, match="no environment preset or file"):
        envs.load("nowhere")


@pytest.mark.parametrize("body, message", [
    ("[[obstacles]]\nx = 0.5\ny = 0.0\n[[obstacles]]\nx = 0.55\ny = 0.02\n", "overlap"),
    ("start_pose = [0.5, 0.0, 0.0]\n[[obstacles]]\nx = 0.6\ny = 0.0\n", "start .* inside"),
    ('target = "still"\ntarget_start = [0.8, 0.0]\n[[obstacles]]\nx = 0.82\ny = 0.0\n',
     "ball .* inside obstacle 0"),
    ("[[obstacles]]\nx = 0.5\ny = 0.0\nheight = 0.9\n", "height 0.9 outside"),
    ("[[obstacles]]\nx = 0.5\n", "needs x and y"),
    ("[[obstacles]]\nx = 0.5\ny = 0.0\ncolour = 3\n", "unknown fields colour"),
    ('obstacles = "many"\n', "list of tables"),
    ('[[obstacles]]\nx = 0.6\ny = 0.0\nmotion = "shuttle"\nspeed = 0.05\npath_radius = 0.3\n'
     "[[obstacles]]\nx = 0.6\ny = 0.25\nradius = 0.05\n",
     r"obstacles 0 and 1 run into each other on their paths \(at t = \d"),
    ('target = "circle"\ntarget_start = [0.6, 0.0]\n[[obstacles]]\nx = 0.45\ny = 0.15\n',
     "the ball and obstacle 0 run into each other on their paths"),
])
def test_bad_obstacle_files_are_named(tmp_path, body, message):
    p = tmp_path / "room.toml"
    p.write_text(body)
    with pytest.raises(ValueError, match=f"environment room: .*{message}"):
        envs.load(str(p))


@pytest.mark.parametrize("body, message", [
    ('{"sensor_noise": true}', "sensor_noise must be a number, not True"),
    ('{"floor_seed": "x"}', "floor_seed must be a number, not 'x'"),
    ('{"floor_seed": 1.5}', "floor_seed must be a whole number, not 1.5"),
    ('{"floor_seed": -1}', r"floor_seed outside \[0, 2\*\*32\)"),
    ('{"target_speed": "fast"}', "target_speed must be a number"),
    ('{"target_speed": 3}', "target_speed outside"),
    ('{"lighting_drift": null}', "lighting_drift must be a number, not None"),
    ('{"sensor_noise": NaN}', "sensor_noise must be finite"),
    ('{"sensor_noise": 1' + "0" * 400 + '}', r"sensor_noise must be finite, not 1000+\.\.\.$"),
    ('{"start_pose": 5}', "start_pose must be a list of 3 numbers, not 5"),
    ('{"start_pose": [1, 2]}', "start_pose must be a list of 3 numbers"),
    ('{"target_start": [0.5, "a"]}', r"target_start\[1\] must be a number"),
    ('{"target": 3}', "target must be a string, not 3"),
    ('{"obstacles": [{"x": true, "y": 0}]}', "obstacle 0: x must be a number, not True"),
    ('{"obstacles": [{"x": 0.5, "y": 0, "motion": 1}]}', "obstacle 0: motion must be a string"),
])
def test_environment_fields_of_the_wrong_kind_are_named(tmp_path, body, message):
    """A value of the wrong kind is refused by its field's name when the file is read, not
    taken as it is (a bool as a number, a string as a speed) to fail in the world later."""
    p = tmp_path / "room.json"
    p.write_text(body)
    with pytest.raises(ValueError, match=f"^environment room: {message}"):
        envs.load(str(p))


def test_obstacle_file_loads(tmp_path):
    p = tmp_path / "room.toml"
    p.write_text('target = "still"\ntarget_start = [0.8, 0.0]\n'
                 '[[obstacles]]\nx = 0.5\ny = 0.15\nradius = 0.05\nheight = 0.3\n'
                 '[[obstacles]]\nx = 0.9\ny = -0.4\nmotion = "shuttle"\nspeed = 0.04\n')
    env = envs.load(str(p))
    assert len(env.obstacles) == 2 and env.obstacles[1].motion == "shuttle"
    w = World(env)
    w.render()
    assert (w.labels == 0).any() and (w.labels == -2).any()  # obstacle 0 and the ball in view


def test_too_many_obstacles_are_named(tmp_path):
    p = tmp_path / "crowd.toml"
    p.write_text("".join(f"[[obstacles]]\nx = {0.5 + 0.3 * i}\ny = 3.0\nradius = 0.05\n"
                         for i in range(40)))
    with pytest.raises(ValueError, match="40 obstacles, at most 32"):
        envs.load(str(p))
