"""A recording as a rosbag2 directory that ROS 2 tools open (``roboinfant export ros2``).

Written with the ``rosbags`` library (MCAP storage, CDR, ``metadata.yaml``), its ROS 2 Humble
type store, never by hand. Header stamps are sim time. What goes where:

- ``camera/frame`` -> ``sensor_msgs/msg/Image`` (mono8) on ``/<robot>/camera/image_raw`` and a
  ``sensor_msgs/msg/CameraInfo`` beside it: the renderer's nominal pinhole (focal length, centre),
  not anything the robot learned;
- ``tracker/flow`` -> ``visualization_msgs/msg/ImageMarker`` (LINE_LIST, each valid block's
  displacement) on ``/<robot>/tracker/flow_markers``; ``tracker/target`` and ``tracker/obstacles``
  -> ImageMarker boxes (LINE_LIST) on ``/<robot>/tracker/target_marker`` and ``…/obstacle_markers``;
- ``motor/wheels`` -> ``geometry_msgs/msg/Twist`` on ``/<robot>/cmd_vel``: v and ω by eq. (1)
  from the command's wheel speeds and the motor's *nominal* wheel radius and base
  (``MotorConfig.wheel_radius``, ``wheel_base``), never world_sim's true, unequal wheels;
- ``sim/truth`` -> ``nav_msgs/msg/Odometry`` on ``/<robot>/odom`` and ``tf2_msgs/msg/TFMessage``
  (odom -> base_link) on ``/tf``;
- every message (these too) as ``std_msgs/msg/String`` JSON on ``/<robot>/json/<stream>``.
"""

from __future__ import annotations

import json
import os
import shutil
from collections.abc import Callable
from typing import Any

import numpy as np
from rosbags.rosbag2 import Writer
from rosbags.rosbag2.enums import StoragePlugin
from rosbags.typesys import Stores, get_typestore

from roboinfant.messages import msgs, topics
from roboinfant.motor.core import MotorConfig
from roboinfant.recording import record
from roboinfant.tools.foxglove_view import as_json
from roboinfant.world_sim.camera import Camera

TS = get_typestore(Stores.ROS2_HUMBLE)
T = TS.types


def _stamp(t: float) -> Any:
    sec = int(t)
    return T["builtin_interfaces/msg/Time"](sec=sec, nanosec=int(round((t - sec) * 1e9)))


def _header(t: float, frame: str) -> Any:
    return T["std_msgs/msg/Header"](stamp=_stamp(t), frame_id=frame)


def _point(x: float, y: float) -> Any:
    return T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0)


def _color(r: float, g: float, b: float) -> Any:
    return T["std_msgs/msg/ColorRGBA"](r=r, g=g, b=b, a=1.0)


def _lines(t: float, ns: str, segments: list[tuple[float, float, float, float]],
           color: Any) -> Any:
    """An ImageMarker LINE_LIST of (x0, y0, x1, y1) segments, in image pixels."""
    m = T["visualization_msgs/msg/ImageMarker"]
    pts = [p for x0, y0, x1, y1 in segments for p in (_point(x0, y0), _point(x1, y1))]
    return m(header=_header(t, "camera"), ns=ns, id=0, type=m.LINE_LIST, action=m.ADD,
             position=_point(0, 0), scale=1.0, outline_color=color, filled=0,
             fill_color=_color(0, 0, 0), lifetime=T["builtin_interfaces/msg/Duration"](
                 sec=0, nanosec=0), points=pts, outline_colors=[])


def _box_edges(boxes: np.ndarray) -> list[tuple[float, float, float, float]]:
    out = []
    for x, y, w, h in np.asarray(boxes, float).reshape(-1, 4):
        out += [(x, y, x + w, y), (x + w, y, x + w, y + h), (x + w, y + h, x, y + h),
                (x, y + h, x, y)]
    return out


class Converter:
    """One roboinfant message -> its (topic, ROS 2 type, message) views."""

    def __init__(self, robot: str, motor: MotorConfig | None = None,
                 camera: Camera | None = None) -> None:
        self.robot, self.motor, self.camera = robot, motor or MotorConfig(), camera or Camera()

    def convert(self, stream: str, msg: msgs.Message) -> list[tuple[str, str, Any]]:
        """The views of one message (its JSON always among them)."""
        r, out = f"/{self.robot}", []
        if isinstance(msg, msgs.Frame):
            img = np.ascontiguousarray(msg.image, np.uint8)
            h, w = img.shape
            out.append((f"{r}/camera/image_raw", "sensor_msgs/msg/Image", T[
                "sensor_msgs/msg/Image"](header=_header(msg.t, "camera"), height=h, width=w,
                                         encoding="mono8", is_bigendian=0, step=w,
                                         data=img.reshape(-1))))
            k = self.camera.intrinsics()
            p = np.hstack([k, np.zeros((3, 1))])
            out.append((f"{r}/camera/camera_info", "sensor_msgs/msg/CameraInfo", T[
                "sensor_msgs/msg/CameraInfo"](
                    header=_header(msg.t, "camera"), height=h, width=w,
                    distortion_model="plumb_bob", d=np.zeros(5), k=k.reshape(-1),
                    r=np.eye(3).reshape(-1), p=p.reshape(-1), binning_x=0, binning_y=0,
                    roi=T["sensor_msgs/msg/RegionOfInterest"](x_offset=0, y_offset=0, height=0,
                                                              width=0, do_rectify=False))))
        elif isinstance(msg, msgs.FlowField):
            c, v = msg.centers.reshape(-1, 2), msg.vectors.reshape(-1, 2)
            segs = [(cx, cy, cx + dx, cy + dy) for (cx, cy), (dx, dy), ok
                    in zip(c, v, msg.valid.reshape(-1), strict=True) if ok]
            out.append((f"{r}/tracker/flow_markers", "visualization_msgs/msg/ImageMarker",
                        _lines(msg.t, "flow", segs, _color(0.1, 0.9, 0.1))))
        elif isinstance(msg, msgs.TargetObservation):
            boxes = np.array([[msg.x - msg.size / 2, msg.y - msg.size / 2, msg.size, msg.size]]
                             if msg.found else np.zeros((0, 4)))
            out.append((f"{r}/tracker/target_marker", "visualization_msgs/msg/ImageMarker",
                        _lines(msg.t, "target", _box_edges(boxes), _color(1.0, 0.6, 0.0))))
        elif isinstance(msg, msgs.ObstacleCandidates):
            out.append((f"{r}/tracker/obstacle_markers", "visualization_msgs/msg/ImageMarker",
                        _lines(msg.t, "obstacles", _box_edges(msg.boxes), _color(1, 0.1, 0.1))))
        elif isinstance(msg, msgs.WheelCommand):
            m = self.motor  # eq. (1) with the nominal geometry: equal wheels
            v = m.wheel_radius / 2 * (msg.omega_r + msg.omega_l)
            omega = m.wheel_radius / m.wheel_base * (msg.omega_r - msg.omega_l)
            vec = T["geometry_msgs/msg/Vector3"]
            out.append((f"{r}/cmd_vel", "geometry_msgs/msg/Twist", T["geometry_msgs/msg/Twist"](
                linear=vec(x=v, y=0.0, z=0.0), angular=vec(x=0.0, y=0.0, z=omega))))
        elif isinstance(msg, msgs.SimTruth):
            out += self._odometry(msg)
        out.append((f"{r}/json/{stream}", "std_msgs/msg/String",
                    T["std_msgs/msg/String"](data=json.dumps(as_json(msg)))))
        return out

    def _odometry(self, msg: msgs.SimTruth) -> list[tuple[str, str, Any]]:
        x, y, th = (float(a) for a in msg.pose)
        vec, quat = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
        q = quat(x=0.0, y=0.0, z=float(np.sin(th / 2)), w=float(np.cos(th / 2)))
        pose = T["geometry_msgs/msg/Pose"](position=T["geometry_msgs/msg/Point"](
            x=x, y=y, z=0.0), orientation=q)
        v, omega = (float(a) for a in msg.velocity)
        odom = T["nav_msgs/msg/Odometry"](
            header=_header(msg.t, "odom"), child_frame_id="base_link",
            pose=T["geometry_msgs/msg/PoseWithCovariance"](pose=pose, covariance=np.zeros(36)),
            twist=T["geometry_msgs/msg/TwistWithCovariance"](
                twist=T["geometry_msgs/msg/Twist"](linear=vec(x=v, y=0.0, z=0.0),
                                                   angular=vec(x=0.0, y=0.0, z=omega)),
                covariance=np.zeros(36)))
        tf = T["geometry_msgs/msg/TransformStamped"](
            header=_header(msg.t, "odom"), child_frame_id="base_link",
            transform=T["geometry_msgs/msg/Transform"](translation=vec(x=x, y=y, z=0.0),
                                                       rotation=q))
        return [(f"/{self.robot}/odom", "nav_msgs/msg/Odometry", odom),
                ("/tf", "tf2_msgs/msg/TFMessage", T["tf2_msgs/msg/TFMessage"](transforms=[tf]))]


def recorded_camera(src: str) -> Camera:
    """The camera the recording's world_sim rendered through: its environment's ``[body]``
    (the run's world_sim flags name the environment, ``--env``), else today's camera."""
    from roboinfant.world_sim import envs
    argv = record.run_metadata_of(src).get("services", {}).get("world_sim", [])
    given = [argv[i + 1] for i, a in enumerate(argv[:-1]) if a == "--env"]
    env = given[-1] if given else None  # the last one given, as world_sim's flags take it
    try:
        return envs.load(env).body.camera() if isinstance(env, str) else Camera()
    except ValueError:  # the environment file is not here any more
        return Camera()


def export(src: str, dst: str, robot: str = topics.DEFAULT_ROBOT,
           progress: Callable[[], None] | None = None) -> record.ExportStats:
    """Write ``src``'s messages of ``robot`` as a new rosbag2 directory ``dst`` (built as
    ``dst.part`` and renamed when done); RecordingError if ``src`` is not a recording,
    FileExistsError if ``dst`` exists. A damaged recording exports what came before the
    damage."""
    if os.path.exists(dst):
        raise FileExistsError(f"{dst} exists")
    stats = record.ExportStats()
    work = dst.rstrip(os.sep) + ".part"  # the bag is built in here under its own name
    if os.path.exists(work):
        shutil.rmtree(work)
    os.makedirs(work)
    part = os.path.join(work, os.path.basename(dst.rstrip(os.sep)))
    conv = Converter(robot, camera=recorded_camera(src))  # CameraInfo's K: the body's camera
    conns: dict[str, Any] = {}
    writer = Writer(part, version=Writer.VERSION_LATEST, storage_plugin=StoragePlugin.MCAP)
    writer.open()
    try:
        for stream, msg, _ in record.decoded(src, robot, stats, progress):
            stamp = int(round(msg.t * 1e9))  # sim time
            for topic, typename, view in conv.convert(stream, msg):
                conn = conns.get(topic)
                if conn is None:
                    conn = conns[topic] = writer.add_connection(topic, typename, typestore=TS)
                writer.write(conn, stamp, TS.serialize_cdr(view, typename))
                stats.written += 1
    except BaseException:
        writer.close()
        shutil.rmtree(work, ignore_errors=True)
        raise
    writer.close()
    os.replace(part, dst)
    os.rmdir(work)
    stats.topics = sorted(conns)
    return stats
