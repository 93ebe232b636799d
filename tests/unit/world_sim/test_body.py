"""The robot's body in the environment file (``[body]``): today's body by default, each key
doing what it says in the world world_sim moves and renders, each bad value one line naming it,
and the exports' camera the recorded body's."""

import dataclasses
import json
import math

import numpy as np
import pytest

from roboinfant.recording import record
from roboinfant.recording.ros2_export import Converter, recorded_camera
from roboinfant.world_sim import envs
from roboinfant.world_sim.body import RANGES, Body
from roboinfant.world_sim.camera import Camera
from roboinfant.world_sim.core import World
from roboinfant.world_sim.physics import TrueParams

OTHER = {"radius_right": 0.034, "radius_left": 0.032, "wheel_base": 0.36, "motor_lag": 0.1,
         "camera_height": 0.28, "camera_tilt_deg": 34.0, "focal_px": 230.0,
         "camera_forward": 0.02}


def env_file(tmp_path, body: dict, base: str = "target") -> str:
    """An environment file: ``base``'s fields and a [body] table."""
    lines = [f'name = "{base}-body"', 'target = "still"', "[body]"]
    lines += [f"{k} = {v}" for k, v in body.items()]
    path = tmp_path / "env.toml"
    path.write_text("\n".join(lines) + "\n")
    return str(path)


def test_the_default_body_is_todays():
    assert Body().params() == TrueParams() and Body().camera() == Camera()
    w = World(envs.load("youth"))
    assert w.params == TrueParams() and w.camera == Camera()


def test_each_key_does_what_it_says(tmp_path):
    w = World(envs.load(env_file(tmp_path, OTHER)))
    assert w.params == TrueParams(radius_r=0.034, radius_l=0.032, wheel_base=0.36,
                                  motor_lag=0.1)
    assert w.camera.focal == 230.0 and w.camera.height_m == 0.28
    assert math.isclose(w.camera.tilt, math.radians(34.0)) and w.camera.forward == 0.02
    nominal = World(envs.load("target"))
    for world in (w, nominal):  # the same wheel command for 30 frames, from rest
        for _ in range(30):
            world.step(4.0, 4.0)
    # bigger wheels go further; a slower motor has not caught up as far: both in the distance
    ratio = w.state.pose[0] / nominal.state.pose[0]
    assert 1.05 < ratio < 1.25, ratio
    assert not np.array_equal(w.render(), nominal.render())  # another eye sees another image
    assert w.camera.intrinsics()[0, 0] == 230.0


@pytest.mark.parametrize("key", list(RANGES))
def test_a_value_out_of_its_range_is_one_line_naming_it(tmp_path, key):
    lo, hi, unit = RANGES[key]
    with pytest.raises(ValueError) as exc:
        envs.load(env_file(tmp_path, {key: hi * 2 + 1}))
    text = str(exc.value)
    assert f"body.{key}" in text and unit in text and "\n" not in text


def test_a_wrong_key_or_kind_is_refused(tmp_path):
    with pytest.raises(ValueError, match="body.unknown fields wheel_size"):
        envs.load(env_file(tmp_path, {"wheel_size": 0.03}))
    with pytest.raises(ValueError, match="body.focal_px must be a number"):
        envs.load(env_file(tmp_path, {"focal_px": '"wide"'}))
    bad = tmp_path / "bad.toml"
    bad.write_text('name = "x"\nbody = 3\n')
    with pytest.raises(ValueError, match="body must be a table"):
        envs.load(str(bad))


def test_the_ros2_exports_camera_info_is_the_recorded_bodys(tmp_path):
    env = env_file(tmp_path, {"focal_px": 230.0})
    rec = str(tmp_path / "run.mcap")
    run = {"up": ["roboinfant", "up"],  # the graph's --env, then up's --world-sim-args one
           "services": {"world_sim": ["--env", "empty", "--seed", "0", "--env", env]}}
    w = record.RecordingWriter(rec, {"run": json.dumps(run)})
    w.close()
    cam = recorded_camera(rec)
    assert cam.focal == 230.0
    k = Converter("r0", camera=cam).camera.intrinsics()
    assert k[0, 0] == k[1, 1] == 230.0
    plain = str(tmp_path / "plain.mcap")
    record.RecordingWriter(plain).close()
    assert recorded_camera(plain) == Camera()  # no run said: today's camera


def test_world_sim_and_the_pixel_pipelines_take_the_body_from_the_file(tmp_path,
                                                                        sensorimotor_file):
    """What `up --world-sim-args "--env FILE"` and `eval youth --env FILE --pixels` run on."""
    from roboinfant.lab.childhood import wheel_table
    from roboinfant.lab.pixel_youth import PixelYouth
    from roboinfant.world_sim.settings import WorldSimConfig
    from roboinfant.world_sim.step import SimStep
    body = Body(**OTHER)
    env = env_file(tmp_path, OTHER)
    assert SimStep(WorldSimConfig(env=env)).world.params == body.params()
    youth = env_file(tmp_path, OTHER, base="youth")
    text = open(youth).read().replace('target = "still"', 'target = "still"\nlayout = "youth"')
    open(youth, "w").write(text)
    pixels = PixelYouth([3], wheel_table(), youth, sensorimotor_file)
    assert pixels.worlds[0].camera == body.camera() and pixels.worlds[0].params == body.params()


def test_every_preset_goes_to_a_file_and_back_on_a_body(tmp_path):
    body = Body(**OTHER)
    for name, preset in envs.PRESETS.items():
        path = tmp_path / f"{name}.toml"
        path.write_text(envs.to_toml(dataclasses.replace(preset, body=body)))
        assert envs.load(str(path)) == dataclasses.replace(preset, body=body), name
    assert envs.body_of(str(tmp_path / "youth.toml")) == body
