"""Tracker adapter: camera/frame, the operator's sim/event and (with --model) motor/wheels in;
tracker/flow, tracker/target and (with --model) tracker/obstacles out (the candidates, where
they meet the floor, and the obstacle memory)."""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from roboinfant import bus, egomotion, msgs
from roboinfant.actions import CAMERA_HEIGHT, CAMERA_WIDTH, STOP_ACTION
from roboinfant.tracker import correlation
from roboinfant.tracker.core import FlowTracker, TrackerConfig, compute_flow, empty_flow
from roboinfant.tracker.obstacles import ObstacleConfig, ObstacleDetector, load_model
from roboinfant.tracker.target import TargetConfig, TargetTracker

COMMAND_WAIT = 0.25  # realtime: s a frame's obstacle detection waits for the command that moved it


def setup(node: bus.Node, cfg: TrackerConfig) -> Callable[[], None]:
    """One flow field and one target observation per frame (and, with a model, obstacle
    candidates); the tick that lets a detection stop waiting for its command."""
    tracker = FlowTracker(cfg)
    target = TargetTracker(TargetConfig())
    warm = np.zeros((CAMERA_HEIGHT, CAMERA_WIDTH), np.uint8)
    compute_flow(cfg, warm, warm)  # load the compiled kernels before the first frame arrives
    correlation.warm_up()
    flow_pub = node.publisher("tracker/flow")
    target_pub = node.publisher("tracker/target")
    # waiting: (frame, flow, box, since) of a frame whose detection waits for the command that
    # moved the robot into it (motor/wheels and camera/frame come from different processes,
    # so a frame can arrive first); it goes ahead with what is known on the next frame, when
    # world_sim says it held that command (lockstep), or after COMMAND_WAIT seconds (realtime)
    state: dict = {"pending": None, "episode": -1, "pointed": False, "waiting": None,
                   "unpointed": 0}
    detector = None
    commands: dict[int, int] = {}  # frame_seq -> the action commanded for it
    if cfg.model:
        size = (CAMERA_HEIGHT, CAMERA_WIDTH)
        centers = empty_flow(cfg, *size).centers
        detector = ObstacleDetector(ObstacleConfig(threshold=cfg.obstacle_threshold),
                                    load_model(cfg.model, centers, size), centers, size,
                                    geometry=egomotion.from_model(cfg.model))
        obstacles_pub = node.publisher("tracker/obstacles")

        def on_wheels(cmd: msgs.WheelCommand) -> None:
            commands[cmd.frame_seq] = cmd.action if cmd.action >= 0 else STOP_ACTION
            for old in [k for k in commands if k < cmd.frame_seq - 16]:
                del commands[old]
            waiting = state["waiting"]
            if waiting is not None and waiting[0].frame_seq - 1 == cmd.frame_seq:
                detect(*waiting)  # the command that caused the parked frame's motion

        node.subscribe("motor/wheels", on_wheels)
    recent: dict[int, msgs.Frame] = {}  # the last few frames, by frame_seq

    def select(image: np.ndarray, box: tuple[float, ...] | None) -> None:
        state["pointed"] = True
        if box is None:  # the operator could not point at it: report it lost until seen
            return
        try:
            target.select(image, box)
        except ValueError as exc:
            node.bad_log.warning("select", f"cannot select the target: {exc}")

    def on_event(ev: msgs.SimEvent) -> None:
        if ev.kind == "held" and detector is not None:
            # no command came for frame ev.frame_seq: the world stepped with the last one
            if ev.frame_seq - 1 in commands:
                commands.setdefault(ev.frame_seq, commands[ev.frame_seq - 1])
            waiting = state["waiting"]
            if waiting is not None and waiting[0].frame_seq - 1 == ev.frame_seq:
                detect(*waiting)
            return
        if ev.kind != "operator":
            return
        if ev.box.size not in (0, 4):
            node.bad_log.warning("operator", f"operator event with a box of {ev.box.size} "
                                 "numbers, not x, y, w, h")
            return
        box = tuple(float(v) for v in ev.box) if ev.box.size else None
        frame = recent.get(ev.frame_seq)
        if frame is not None and frame.episode == ev.episode == state["episode"]:
            select(frame.image, box)  # its frame was handled first (callbacks race): use it now
            report(frame)
        else:
            state["pending"] = (ev.frame_seq, ev.episode, box)

    def on_frame(frame: msgs.Frame) -> None:
        if state["waiting"] is not None:
            detect(*state["waiting"])  # the last frame's command never came: go on without it
        if frame.episode != state["episode"]:
            state["episode"] = frame.episode
            target.reference = None  # a new episode: wait for the operator
            state["pointed"], state["unpointed"] = False, 0
            if detector is not None:
                detector.reset()
        recent[frame.frame_seq] = frame
        for old in [k for k in recent if k < frame.frame_seq - 8]:
            del recent[old]
        pending = state["pending"]
        if pending is not None and pending[0] == frame.frame_seq:
            state["pending"] = None
            select(frame.image, pending[2])
        seen = None
        if state["pointed"]:  # else no target was pointed out in this episode: nothing to say
            seen = report(frame)  # first: pursuit acts on it alone, the flow is not in its way
        else:
            state["unpointed"] += 1
            if state["unpointed"] >= 2:
                # a second frame of this episode and still no pointing: the operator pointed
                # before this tracker started (a restart), and will not again until the next
                # episode; the target is not seen (the behaviours go on, searching)
                target_pub.put(msgs.TargetObservation(
                    t=frame.t, seq=0, frame_seq=frame.frame_seq, found=False,
                    lost_side="none", x=0.0, y=0.0, size=0.0, size_level=0, score=0.0,
                    episode=frame.episode))
        flow = tracker.update(frame.image, frame.episode, frame.frame_seq)
        flow_pub.put(msgs.FlowField(t=frame.t, seq=0, frame_seq=frame.frame_seq,
                                    vectors=flow.vectors, sad=flow.sad, valid=flow.valid,
                                    centers=flow.centers))
        if detector is not None:
            box = None
            if seen is not None and seen.found:
                box = (seen.x - seen.size / 2, seen.y - seen.size / 2, seen.size, seen.size)
            if flow.valid.any() and frame.frame_seq - 1 not in commands:
                state["waiting"] = (frame, flow, box, time.monotonic())
            else:
                detect(frame, flow, box)

    def detect(frame: msgs.Frame, flow, box, _since: float = 0.0) -> None:
        """Obstacle candidates of a frame (§4.3(a)), given the action in force."""
        state["waiting"] = None
        action = commands.get(frame.frame_seq - 1) if flow.valid.any() else None
        cands = detector.update(frame.image, flow.vectors, flow.valid, action, box)
        obstacles_pub.put(msgs.ObstacleCandidates(t=frame.t, seq=0, frame_seq=frame.frame_seq,
                                                  boxes=cands.boxes, scores=cands.scores,
                                                  episode=frame.episode, base=cands.base,
                                                  memory=cands.memory, motion=cands.motion))

    def tick() -> None:
        waiting = state["waiting"]
        if (cfg.clock == "realtime" and waiting is not None
                and time.monotonic() - waiting[3] > COMMAND_WAIT):
            detect(*waiting)

    def report(frame: msgs.Frame):
        seen = target.update(frame.image)
        target_pub.put(msgs.TargetObservation(
            t=frame.t, seq=0, frame_seq=frame.frame_seq, found=seen.found,
            lost_side=seen.lost_side, x=seen.x, y=seen.y, size=max(seen.size, 0.0),
            size_level=seen.size_level, score=seen.score, episode=frame.episode))
        return seen

    node.subscribe("sim/event", on_event)
    node.subscribe("camera/frame", on_frame)
    return tick
