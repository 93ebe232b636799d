"""What a person sees of a run in Foxglove: roboinfant's messages as Foxglove schemas.

Pure conversions, no I/O: ``Converter.convert`` turns one decoded message into the Foxglove
messages it shows as, each with its topic:

- ``camera/frame`` -> ``RawImage`` (mono8, the frame's bytes unchanged) on ``/<robot>/camera``;
- ``tracker/flow``, ``tracker/target``, ``tracker/obstacles`` -> ``ImageAnnotations`` drawn on
  that image (flow arrows green, the target box yellow, obstacle candidates red), stamped with
  their frame's time so that Foxglove pairs them with it;
- ``sim/truth`` -> ``FrameTransform`` world -> base_link on ``/<robot>/tf`` and a ``SceneUpdate``
  (robot, ball, obstacles) on ``/<robot>/scene`` for the 3D panel;
- ``sim/event`` -> ``Log`` on ``/<robot>/log``;
- every other stream -> JSON with a JSON Schema (arrays as nested lists), on ``/<robot>/<stream>``.

``compose/foxglove_layout.json`` arranges these topics for robot ``r0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from foxglove import messages as fm

from roboinfant.messages import msgs
from roboinfant.world_sim.physics import ROBOT_RADIUS as ROBOT_RADIUS_M

FLOW_GAIN = 3.0  # flow arrows are drawn this many times their length, as in `roboinfant video`
SIM_EPOCH_NS = 0  # sim time t is shown as seconds since the Unix epoch (t = 0 -> 1970-01-01)

GREEN = fm.Color(r=0.0, g=0.86, b=0.0, a=1.0)
YELLOW = fm.Color(r=1.0, g=0.86, b=0.0, a=1.0)
RED = fm.Color(r=1.0, g=0.1, b=0.1, a=1.0)
BALL = fm.Color(r=1.0, g=0.45, b=0.0, a=1.0)
ROBOT = fm.Color(r=0.2, g=0.5, b=1.0, a=0.8)
OBSTACLE = fm.Color(r=0.6, g=0.6, b=0.6, a=0.9)
CLEAR = fm.Color(r=0.0, g=0.0, b=0.0, a=0.0)

IMAGE_STREAMS = ("tracker/flow", "tracker/target", "tracker/obstacles")


def stamp(t: float) -> fm.Timestamp:
    """A Foxglove timestamp of sim time ``t`` seconds."""
    ns = SIM_EPOCH_NS + int(round(max(t, 0.0) * 1e9))
    return fm.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)


def topic(robot: str, name: str) -> str:
    """The Foxglove topic of a view ``name`` of ``robot``, e.g. ``/r0/camera``."""
    return f"/{robot}/{name}"


def image(frame: msgs.Frame) -> fm.RawImage:
    """A camera frame as a mono8 RawImage, its bytes unchanged."""
    img = np.ascontiguousarray(frame.image, dtype=np.uint8)
    h, w = img.shape
    return fm.RawImage(timestamp=stamp(frame.t), frame_id="camera", width=w, height=h,
                       encoding="mono8", step=w, data=img.tobytes())


def flow_arrows(flow: msgs.FlowField, t: float) -> fm.ImageAnnotations:
    """The valid flow vectors as line segments from each block centre (tracker/flow)."""
    ok = flow.valid.reshape(-1)
    c = flow.centers.reshape(-1, 2)[ok].astype(float)
    d = flow.vectors.reshape(-1, 2)[ok].astype(float)
    pts = []
    for (x, y), (dx, dy) in zip(c, d, strict=True):
        pts += [fm.Point2(x=x, y=y), fm.Point2(x=x + FLOW_GAIN * dx, y=y + FLOW_GAIN * dy)]
    lines = [fm.PointsAnnotation(timestamp=stamp(t), type=fm.PointsAnnotationType.LineList,
                                 points=pts, outline_color=GREEN, fill_color=CLEAR,
                                 thickness=1.0)] if pts else []
    starts = [fm.PointsAnnotation(timestamp=stamp(t), type=fm.PointsAnnotationType.Points,
                                  points=pts[0::2], outline_color=GREEN, fill_color=GREEN,
                                  thickness=2.0)] if pts else []
    return fm.ImageAnnotations(points=lines + starts)


def _box(x: float, y: float, w: float, h: float, t: float, color: fm.Color
         ) -> fm.PointsAnnotation:
    corners = [(x, y), (x + w, y), (x + w, y + h), (x, y + h)]
    return fm.PointsAnnotation(timestamp=stamp(t), type=fm.PointsAnnotationType.LineLoop,
                               points=[fm.Point2(x=float(a), y=float(b)) for a, b in corners],
                               outline_color=color, fill_color=CLEAR, thickness=2.0)


def _label(x: float, y: float, text: str, t: float, color: fm.Color) -> fm.TextAnnotation:
    return fm.TextAnnotation(timestamp=stamp(t), position=fm.Point2(x=float(x), y=float(y)),
                             text=text, font_size=10.0, text_color=color, background_color=CLEAR)


def target_box(obs: msgs.TargetObservation, t: float) -> fm.ImageAnnotations:
    """The target routine's box (tracker/target); empty when the target is lost."""
    if not obs.found:
        return fm.ImageAnnotations(texts=[_label(4, 12, f"target lost {obs.lost_side}", t,
                                                 YELLOW)])
    r = obs.size / 2
    return fm.ImageAnnotations(points=[_box(obs.x - r, obs.y - r, obs.size, obs.size, t, YELLOW)],
                               texts=[_label(obs.x - r, obs.y - r - 2, "target", t, YELLOW)])


def obstacle_boxes(obs: msgs.ObstacleCandidates, t: float) -> fm.ImageAnnotations:
    """The obstacle candidates of §4.3(a) (tracker/obstacles)."""
    boxes = [_box(*map(float, b), t, RED) for b in obs.boxes]
    texts = [_label(b[0], b[1] - 2, f"{s:.1f}", t, RED)
             for b, s in zip(obs.boxes, obs.scores, strict=True)]
    return fm.ImageAnnotations(points=boxes, texts=texts)


NOMINAL_CAMERA_HEIGHT_M = 0.25  # the body's nominal drawing: the memory's unit in metres


def memory_scene(obs: msgs.ObstacleCandidates) -> fm.SceneUpdate:
    """The tracker's obstacle memory in the robot's frame (base_link), as rings on the floor,
    fresh ones opaque and old ones faint (tracker/obstacles' ``memory``, camera heights drawn
    at the body's nominal camera height)."""
    u = NOMINAL_CAMERA_HEIGHT_M
    cyl = [fm.CylinderPrimitive(pose=_pose(u * mx, u * my, 0.01),
                                size=fm.Vector3(x=2 * u * mr, y=2 * u * mr, z=0.02),
                                bottom_scale=1.0, top_scale=1.0,
                                color=fm.Color(r=0.6, g=0.2, b=0.8,
                                               a=float(max(0.15, 1.0 - age / 300.0))))
           for mx, my, mr, age in np.asarray(obs.memory, float).reshape(-1, 4)]
    return fm.SceneUpdate(entities=[fm.SceneEntity(timestamp=stamp(obs.t), frame_id="base_link",
                                                   id="memory", frame_locked=True,
                                                   cylinders=cyl)])


def _yaw(theta: float) -> fm.Quaternion:
    return fm.Quaternion(x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2))


def _pose(x: float, y: float, z: float, theta: float = 0.0) -> fm.Pose:
    return fm.Pose(position=fm.Vector3(x=float(x), y=float(y), z=float(z)),
                   orientation=_yaw(theta))


def robot_transform(truth: msgs.SimTruth) -> fm.FrameTransform:
    """The robot's pose as the transform world -> base_link (sim/truth)."""
    x, y, th = map(float, truth.pose)
    return fm.FrameTransform(timestamp=stamp(truth.t), parent_frame_id="world",
                             child_frame_id="base_link",
                             translation=fm.Vector3(x=x, y=y, z=0.0), rotation=_yaw(th))


def scene(truth: msgs.SimTruth) -> fm.SceneUpdate:
    """The top view of sim/truth: the robot's footprint and heading, the ball, the obstacles."""
    ts = stamp(truth.t)
    x, y, th = map(float, truth.pose)
    robot = fm.SceneEntity(
        timestamp=ts, frame_id="world", id="robot", frame_locked=False,
        cylinders=[fm.CylinderPrimitive(pose=_pose(x, y, 0.05, th),
                                        size=fm.Vector3(x=2 * ROBOT_RADIUS_M,
                                                        y=2 * ROBOT_RADIUS_M, z=0.1),
                                        bottom_scale=1.0, top_scale=1.0, color=ROBOT)],
        arrows=[fm.ArrowPrimitive(pose=_pose(x, y, 0.11, th), shaft_length=0.25,
                                  shaft_diameter=0.02, head_length=0.06, head_diameter=0.05,
                                  color=ROBOT)])
    entities = [robot]
    if truth.target.size >= 3:
        bx, by, br = map(float, truth.target[:3])
        entities.append(fm.SceneEntity(
            timestamp=ts, frame_id="world", id="ball",
            spheres=[fm.SpherePrimitive(pose=_pose(bx, by, br),
                                        size=fm.Vector3(x=2 * br, y=2 * br, z=2 * br),
                                        color=BALL)]))
    cyl = [fm.CylinderPrimitive(pose=_pose(ox, oy, oh / 2),
                                size=fm.Vector3(x=2 * orad, y=2 * orad, z=oh),
                                bottom_scale=1.0, top_scale=1.0, color=OBSTACLE)
           for ox, oy, orad, oh in np.asarray(truth.obstacles, float).reshape(-1, 4)]
    entities.append(fm.SceneEntity(timestamp=ts, frame_id="world", id="obstacles",
                                   cylinders=cyl))
    return fm.SceneUpdate(entities=entities)


def event_log(ev: msgs.SimEvent) -> fm.Log:
    """A sim/event as a Log line (collisions as warnings)."""
    level = fm.LogLevel.Warning if ev.kind in ("collision", "held") else fm.LogLevel.Info
    text = f"{ev.kind} (episode {ev.episode}, frame {ev.frame_seq})"
    return fm.Log(timestamp=stamp(ev.t), level=level, name="world_sim",
                  message=f"{text}: {ev.detail}" if ev.detail else text, file="", line=0)


def _json_value(spec: msgs.Spec, value: Any) -> Any:
    if spec.kind == "array":
        return np.asarray(value).tolist()
    if spec.kind == "counts":
        return {str(k): int(v) for k, v in value.items()}
    return value


def as_json(msg: msgs.Message) -> dict[str, Any]:
    """A message as a JSON object: its fields, arrays as nested lists."""
    return {name: _json_value(spec, getattr(msg, name))
            for name, spec in msgs.specs(type(msg)).items()}


def _array_schema(spec: msgs.Spec) -> dict[str, Any]:
    kind = np.dtype(spec.dtype or "<f8").kind
    leaf: dict[str, Any] = {"type": {"b": "boolean", "i": "integer", "u": "integer"}.get(
        kind, "number")}
    for _ in range(max(len(spec.shape or (None,)), 1)):
        leaf = {"type": "array", "items": leaf}
    leaf["description"] = spec.doc
    return leaf


def json_schema(cls: type[msgs.Message]) -> dict[str, Any]:
    """The JSON Schema of ``as_json`` for a message type (what Foxglove's JSON channels want)."""
    props: dict[str, Any] = {}
    for name, spec in msgs.specs(cls).items():
        if spec.kind == "array":
            props[name] = _array_schema(spec)
        elif spec.kind == "counts":
            props[name] = {"type": "object", "description": spec.doc,
                           "additionalProperties": {"type": "integer", "minimum": 0}}
        else:
            props[name] = {"type": {"int": "integer", "float": "number", "bool": "boolean",
                                    "str": "string"}[spec.kind], "description": spec.doc}
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": cls.TYPE,
            "description": (cls.__doc__ or "").strip(), "type": "object",
            "properties": props, "required": list(props)}


@dataclass
class Converter:
    """Stateful only in the frame times it remembers, so that the tracker's annotations carry
    the time of the frame they were computed on."""

    robot: str = "r0"
    frame_times: dict[int, float] = field(default_factory=dict)
    keep: int = 512

    def _frame_time(self, msg: msgs.Message) -> float:
        return self.frame_times.get(msg.frame_seq, msg.t)

    def convert(self, stream: str, msg: msgs.Message) -> list[tuple[str, Any]]:
        """(topic, Foxglove message or JSON dict) pairs for one message of ``stream``."""
        t = topic
        r = self.robot
        if isinstance(msg, msgs.Frame):
            self.frame_times[msg.frame_seq] = msg.t
            while len(self.frame_times) > self.keep:
                del self.frame_times[next(iter(self.frame_times))]
            return [(t(r, "camera"), image(msg))]
        if isinstance(msg, msgs.FlowField):
            return [(t(r, "camera/flow"), flow_arrows(msg, self._frame_time(msg))),
                    (t(r, stream), as_json(msg))]
        if isinstance(msg, msgs.TargetObservation):
            return [(t(r, "camera/target"), target_box(msg, self._frame_time(msg))),
                    (t(r, stream), as_json(msg))]
        if isinstance(msg, msgs.ObstacleCandidates):
            return [(t(r, "camera/obstacles"), obstacle_boxes(msg, self._frame_time(msg))),
                    (t(r, "memory"), memory_scene(msg)), (t(r, stream), as_json(msg))]
        if isinstance(msg, msgs.SimTruth):
            return [(t(r, "tf"), robot_transform(msg)), (t(r, "scene"), scene(msg)),
                    (t(r, stream), as_json(msg))]
        if isinstance(msg, msgs.SimEvent):
            return [(t(r, "log"), event_log(msg)), (t(r, stream), as_json(msg))]
        return [(t(r, stream), as_json(msg))]
