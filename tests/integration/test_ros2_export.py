"""`roboinfant export ros2`: a recording as a rosbag2 directory, read back by two readers that
share nothing with the writer (rosbags' Reader and mcap-ros2-support's decoder)."""

import subprocess
import sys

import numpy as np
import pytest
from mcap_ros2.reader import read_ros2_messages
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from roboinfant import msgs, record
from roboinfant.motor.core import MotorConfig
from tests.integration.harness import Up

CLI = [sys.executable, "-m", "roboinfant.cli"]
FRAMES = 120


@pytest.fixture(scope="module")
def recording(tmp_path_factory):
    path = str(tmp_path_factory.mktemp("ros2") / "run.mcap")
    with Up("--record", path, "--frames", str(FRAMES), "--seed", "4") as up:
        assert up.proc.wait(timeout=180) == 0
    return path


def _first(path: str, stream: str) -> msgs.Message:
    for _, m in record.messages(path, [record.stream_key(stream)], record.Recording(path)):
        return msgs.decode(m.data)
    raise AssertionError(f"no {stream}")


def test_the_bag_holds_the_streams_as_ros2_types(recording, tmp_path):
    bag = tmp_path / "bag"
    r = subprocess.run(CLI + ["export", "ros2", recording, "-o", str(bag)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert (bag / "metadata.yaml").is_file() and (bag / "bag.mcap").is_file()
    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(bag) as reader:
        types = {c.topic: c.msgtype for c in reader.connections}
        counts = {c.topic: c.msgcount for c in reader.connections}
        assert types["/r0/camera/image_raw"] == "sensor_msgs/msg/Image"
        assert types["/r0/camera/camera_info"] == "sensor_msgs/msg/CameraInfo"
        assert types["/r0/tracker/flow_markers"] == "visualization_msgs/msg/ImageMarker"
        assert types["/r0/cmd_vel"] == "geometry_msgs/msg/Twist"
        assert types["/r0/odom"] == "nav_msgs/msg/Odometry"
        assert types["/tf"] == "tf2_msgs/msg/TFMessage"
        assert types["/r0/json/sim/event"] == "std_msgs/msg/String"
        assert counts["/r0/camera/image_raw"] == FRAMES == counts["/r0/odom"]
        first = {}
        for conn, stamp, raw in reader.messages():
            if conn.topic not in first:
                first[conn.topic] = (stamp, ts.deserialize_cdr(raw, conn.msgtype))
    frame = _first(recording, "camera/frame")
    stamp, image = first["/r0/camera/image_raw"]
    assert image.encoding == "mono8" and (image.height, image.width) == frame.image.shape
    assert np.array_equal(np.asarray(image.data).reshape(frame.image.shape), frame.image)
    assert stamp == round(frame.t * 1e9)  # sim time
    cmd = _first(recording, "motor/wheels")
    twist = first["/r0/cmd_vel"][1]
    m = MotorConfig()  # the motor's nominal geometry, not world_sim's true wheels
    assert twist.linear.x == pytest.approx(m.wheel_radius / 2 * (cmd.omega_r + cmd.omega_l))
    assert twist.angular.z == pytest.approx(m.wheel_radius / m.wheel_base
                                            * (cmd.omega_r - cmd.omega_l))
    truth = _first(recording, "sim/truth")
    odom = first["/r0/odom"][1]
    assert (odom.pose.pose.position.x, odom.pose.pose.position.y) == pytest.approx(
        tuple(truth.pose[:2]))
    # the other reader: mcap-ros2-support decodes the same bytes from the bag's MCAP file
    seen = 0
    for m2 in read_ros2_messages(str(bag / "bag.mcap"), topics=["/r0/camera/image_raw"]):
        if seen == 0:
            assert bytes(m2.ros_msg.data) == frame.image.tobytes()
            assert m2.schema.name == "sensor_msgs/msg/Image"
        seen += 1
    assert seen == FRAMES


def test_a_cut_recording_exports_what_is_readable_and_bad_outputs_are_refused(recording,
                                                                             tmp_path):
    cut = tmp_path / "cut.mcap"
    data = open(recording, "rb").read()
    cut.write_bytes(data[:len(data) * 2 // 3])
    bag = tmp_path / "cutbag"
    r = subprocess.run(CLI + ["export", "ros2", str(cut), "-o", str(bag)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 1 and "exported every readable message" in r.stderr
    with Reader(bag) as reader:
        n = sum(c.msgcount for c in reader.connections if c.topic == "/r0/camera/image_raw")
    assert 0 < n < FRAMES
    again = subprocess.run(CLI + ["export", "ros2", str(cut), "-o", str(bag)],
                           capture_output=True, text=True, timeout=60)
    assert again.returncode == 1 and "exists" in again.stderr.strip().splitlines()[-1]
    missing = subprocess.run(CLI + ["export", "ros2", str(tmp_path / "nope.mcap"), "-o",
                                    str(tmp_path / "b2")], capture_output=True, text=True,
                             timeout=60)
    assert missing.returncode == 1 and "nope.mcap" in missing.stderr
    assert not (tmp_path / "b2").exists() and not (tmp_path / "b2.part").exists()
