"""`roboinfant export ros2`: a recording as a rosbag2 directory, read back by two readers that
share nothing with the writer (rosbags' Reader and mcap-ros2-support's decoder)."""

import subprocess
import sys

import numpy as np
import pytest
from mcap_ros2.reader import read_ros2_messages
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_typestore

from roboinfant.messages import msgs
from roboinfant.motor.core import MotorConfig
from roboinfant.recording import record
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
        first, every = {}, {}
        for conn, stamp, raw in reader.messages():
            if conn.topic not in first:
                first[conn.topic] = (stamp, ts.deserialize_cdr(raw, conn.msgtype))
            if conn.topic in ("/r0/odom", "/tf", "/r0/camera/camera_info"):
                every.setdefault(conn.topic, []).append(
                    (stamp, ts.deserialize_cdr(raw, conn.msgtype)))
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
    # CameraInfo as image_proc and RViz read it: the image's size (height rows, width
    # columns), K row-major [fx 0 cx; 0 fy cy; 0 0 1] with the centre of a 320 x 240 image,
    # P = [K | 0], the image's frame and stamp
    h, w = frame.image.shape
    for st, info in every["/r0/camera/camera_info"][:1]:
        assert (info.height, info.width) == (h, w) and st == stamp
        k = np.asarray(info.k).reshape(3, 3)
        assert k[0, 0] == k[1, 1] > 0 and k[0, 1] == k[1, 0] == 0 and list(k[2]) == [0, 0, 1]
        assert (k[0, 2], k[1, 2]) == ((w - 1) / 2, (h - 1) / 2)
        assert np.array_equal(np.asarray(info.p).reshape(3, 4), np.hstack([k, np.zeros((3, 1))]))
        assert info.header.frame_id == image.header.frame_id == "camera"
        assert info.distortion_model == "plumb_bob" and not np.any(info.d)
    # odometry and tf: the heading as a unit quaternion about z, every message (the robot
    # babbles: it turns both ways), stamped with its truth's sim time
    truths = [msgs.decode(m.data) for _, m in record.messages(
        recording, [record.stream_key("sim/truth")], record.Recording(recording))]
    assert len(every["/r0/odom"]) == len(truths) == len(every["/tf"])
    headings = []
    for (st, od), (_, tf), tr in zip(every["/r0/odom"], every["/tf"], truths, strict=True):
        x, y, th = tr.pose
        t = tf.transforms[0]
        assert st == round(tr.t * 1e9) and (od.header.frame_id, od.child_frame_id) == (
            "odom", "base_link") == (t.header.frame_id, t.child_frame_id)
        for q in (od.pose.pose.orientation, t.transform.rotation):
            assert (q.x, q.y) == (0, 0) and q.z ** 2 + q.w ** 2 == pytest.approx(1.0)
            yaw = 2 * np.arctan2(q.z, q.w)
            assert np.angle(np.exp(1j * (yaw - th))) == pytest.approx(0, abs=1e-9)
        assert (t.transform.translation.x, t.transform.translation.y) == pytest.approx((x, y))
        assert od.twist.twist.linear.x == pytest.approx(tr.velocity[0])
        assert od.twist.twist.angular.z == pytest.approx(tr.velocity[1])
        headings.append(th)
    assert np.ptp(headings) > 0.1  # the run turned: a heading's convention was tested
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


def test_a_run_on_another_body_exports_that_bodys_camera(tmp_path):
    """`up --world-sim-args "--env FILE"` with a [body] in FILE: world_sim renders through
    that camera (the frames differ from today's body's), and the export's CameraInfo is that
    camera's, read back by rosbags."""
    env = tmp_path / "body.toml"
    env.write_text('name = "empty-body"\n[body]\nfocal_px = 230\ncamera_tilt_deg = 34\n')
    runs = {}
    for name, extra in (("body", ["--world-sim-args", f"--env {env}"]), ("nominal", [])):
        path = str(tmp_path / f"{name}.mcap")
        with Up("--record", path, "--frames", "30", "--seed", "4", *extra) as up:
            assert up.proc.wait(timeout=180) == 0
        runs[name] = path
    assert not np.array_equal(_first(runs["body"], "camera/frame").image,
                              _first(runs["nominal"], "camera/frame").image)
    bag = tmp_path / "bag"
    r = subprocess.run(CLI + ["export", "ros2", runs["body"], "-o", str(bag)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    ts = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(bag) as reader:
        conn = next(c for c in reader.connections if c.topic == "/r0/camera/camera_info")
        _, _, raw = next(reader.messages(connections=[conn]))
        info = ts.deserialize_cdr(raw, conn.msgtype)
    k = np.asarray(info.k).reshape(3, 3)
    assert k[0, 0] == k[1, 1] == 230.0
