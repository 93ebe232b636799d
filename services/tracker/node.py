"""Tracker adapter: camera/frame in (a frame carries its causes: the action that moved the
robot into it and the operator's pointing); tracker/flow, tracker/target and (with --model)
tracker/obstacles out, each carrying its frame's episode and events."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from roboinfant import bus, egomotion, msgs
from roboinfant.actions import CAMERA_HEIGHT, CAMERA_WIDTH
from roboinfant.tracker import correlation
from roboinfant.tracker.core import FlowTracker, TrackerConfig, compute_flow, empty_flow
from roboinfant.tracker.obstacles import ObstacleConfig, ObstacleDetector, load_model
from roboinfant.tracker.target import TargetConfig, TargetTracker


def setup(node: bus.Node, cfg: TrackerConfig) -> Callable[[], None] | None:
    """One flow field, one target observation and (with a model) one set of obstacle
    candidates per frame, each from that frame alone."""
    tracker = FlowTracker(cfg)
    target = TargetTracker(TargetConfig())
    warm = np.zeros((CAMERA_HEIGHT, CAMERA_WIDTH), np.uint8)
    compute_flow(cfg, warm, warm)  # load the compiled kernels before the first frame arrives
    correlation.warm_up()
    flow_pub = node.publisher("tracker/flow")
    target_pub = node.publisher("tracker/target")
    detector = None
    if cfg.model:
        size = (CAMERA_HEIGHT, CAMERA_WIDTH)
        centers = empty_flow(cfg, *size).centers
        detector = ObstacleDetector(ObstacleConfig(threshold=cfg.obstacle_threshold),
                                    load_model(cfg.model, centers, size), centers, size,
                                    geometry=egomotion.from_model(cfg.model))
        obstacles_pub = node.publisher("tracker/obstacles")
    # pointed: the operator has pointed in this episode (a tracker started mid-episode never
    # hears it, and reports the target unseen until the next episode)
    state = {"episode": -1, "pointed": False}

    def on_frame(frame: msgs.Frame) -> None:
        if frame.episode != state["episode"]:
            state["episode"], state["pointed"] = frame.episode, False
            target.reference = None  # a new episode: wait for the operator
            if detector is not None:
                detector.reset()
        if frame.pointed:
            point(frame)
        events = {"episode": frame.episode, "pointed": frame.pointed,
                  "contact": frame.contact, "collision": frame.collision}
        seen = target.update(frame.image) if state["pointed"] else None
        if seen is None:
            target_pub.put(msgs.TargetObservation(
                t=frame.t, seq=0, frame_seq=frame.frame_seq, found=False, lost_side="none",
                x=0.0, y=0.0, size=0.0, size_level=0, score=0.0, **events))
        else:  # first: pursuit acts on it alone, the flow is not in its way
            target_pub.put(msgs.TargetObservation(
                t=frame.t, seq=0, frame_seq=frame.frame_seq, found=seen.found,
                lost_side=seen.lost_side, x=seen.x, y=seen.y, size=max(seen.size, 0.0),
                size_level=seen.size_level, score=seen.score, **events))
        flow = tracker.update(frame.image, frame.episode, frame.frame_seq)
        flow_pub.put(msgs.FlowField(t=frame.t, seq=0, frame_seq=frame.frame_seq,
                                    vectors=flow.vectors, sad=flow.sad, valid=flow.valid,
                                    centers=flow.centers))
        if detector is not None:
            box = None
            if seen is not None and seen.found:
                box = (seen.x - seen.size / 2, seen.y - seen.size / 2, seen.size, seen.size)
            # §4.3(a): the expected field is the one of the action that moved the robot here
            action = frame.action if flow.valid.any() and frame.action >= 0 else None
            cands = detector.update(frame.image, flow.vectors, flow.valid, action, box)
            obstacles_pub.put(msgs.ObstacleCandidates(
                t=frame.t, seq=0, frame_seq=frame.frame_seq, boxes=cands.boxes,
                scores=cands.scores, base=cands.base, memory=cands.memory,
                motion=cands.motion, **events))

    def point(frame: msgs.Frame) -> None:
        """The operator's one pointing in this episode (an empty box: not in view)."""
        state["pointed"] = True
        if frame.box.size == 0:
            return
        if frame.box.size != 4:
            node.bad_log.warning("operator", f"frame {frame.frame_seq} points with a box of "
                                 f"{frame.box.size} numbers, not x, y, w, h")
            return
        try:
            target.select(frame.image, tuple(float(v) for v in frame.box))
        except ValueError as exc:
            node.bad_log.warning("select", f"cannot select the target: {exc}")

    node.subscribe("camera/frame", on_frame)
    return None
