"""The tracker as a step: one frame in, with its causes (the action that moved the robot into it,
the operator's pointing), and what the tracker makes of it out: the flow field (§3), the
target observation (§4.2.1) and, with a babyhood model, the obstacle candidates (§4.3(a)). Its
state is the cores' own (the last frame, the target's reference, the detector's regions and
memory) and the episode, which a new episode resets. The service's node runs it on the bus;
the lab's pixel pipelines run the same step in one process."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roboinfant.messages import msgs
from roboinfant.messages.episodes import EpisodeWatch
from roboinfant.runtime.outbox import Outbox
from roboinfant.runtime.step import Inputs, part
from roboinfant.science import egomotion
from roboinfant.science.actions import CAMERA_HEIGHT, CAMERA_WIDTH
from roboinfant.tracker.core import FlowTracker, TrackerConfig, empty_flow
from roboinfant.tracker.obstacles import (
    ExpectedFlow,
    ObstacleConfig,
    ObstacleDetector,
    load_model,
)
from roboinfant.tracker.target import TargetConfig, TargetTracker

SIZE = (CAMERA_HEIGHT, CAMERA_WIDTH)


@dataclass(frozen=True)
class Seen:
    """A frame's outputs, in the order they go out (pursuit acts on the target first), and
    what was wrong with the frame's pointing, if anything (kind, text)."""

    target: msgs.TargetObservation
    flow: msgs.FlowField
    obstacles: msgs.ObstacleCandidates | None
    complaints: tuple[tuple[str, str], ...] = ()

    def messages(self) -> list[tuple[str, msgs.Message]]:
        """(stream, message) of each output, in order."""
        out: list[tuple[str, msgs.Message]] = [("tracker/target", self.target),
                                               ("tracker/flow", self.flow)]
        if self.obstacles is not None:
            out.append(("tracker/obstacles", self.obstacles))
        return out


def sighted(detector: ObstacleDetector) -> np.ndarray:
    """The detector's floor sightings of the frame it last saw, (s, 3) x, y, radius."""
    centres, radii = detector.sightings
    return np.column_stack([np.reshape(centres, (-1, 2)), np.reshape(radii, -1)]).astype(
        np.float32)


class TrackerStep:
    """``step(frame) -> Seen``: each output from that frame alone and the state it leaves."""

    def __init__(self, cfg: TrackerConfig, detection: ObstacleConfig | None = None,
                 expected: ExpectedFlow | None = None,
                 geometry: egomotion.FloorGeometry | None = None) -> None:
        self.flow = FlowTracker(cfg)
        self.target = TargetTracker(TargetConfig())
        self.detector: ObstacleDetector | None = None
        if cfg.model or expected is not None:
            centers = empty_flow(cfg, *SIZE).centers
            self.detector = ObstacleDetector(
                detection or ObstacleConfig(threshold=cfg.obstacle_threshold),
                load_model(cfg.model, centers, SIZE) if expected is None else expected,
                centers, SIZE,
                geometry=egomotion.from_model(cfg.model) if geometry is None else geometry)
        self.episodes = EpisodeWatch()  # a tracker started within an episode never hears its
        # pointing, and reports the target unseen until the next episode

    @property
    def outputs(self) -> tuple[str, ...]:
        """The streams this step writes."""
        return ("tracker/target", "tracker/flow") + (
            ("tracker/obstacles",) if self.detector is not None else ())

    def __call__(self, frame: msgs.Frame) -> Seen:
        """The frame's target observation, flow field and obstacle candidates, each carrying
        the frame's episode and events."""
        if self.episodes.see(frame.episode, frame.pointed):
            self.target.reference = None  # a new episode: wait for the operator
            if self.detector is not None:
                self.detector.reset()
        complaints = self._point(frame) if frame.pointed else ()
        events = {"episode": frame.episode, "pointed": frame.pointed,
                  "contact": frame.contact, "collision": frame.collision}
        seen = self.target.update(frame.image) if self.episodes.pointed else None
        if seen is None:
            target = msgs.TargetObservation(
                t=frame.t, seq=0, frame_seq=frame.frame_seq, found=False, lost_side="none",
                x=0.0, y=0.0, size=0.0, size_level=0, score=0.0, **events)
        else:
            target = msgs.TargetObservation(
                t=frame.t, seq=0, frame_seq=frame.frame_seq, found=seen.found,
                lost_side=seen.lost_side, x=seen.x, y=seen.y, size=max(seen.size, 0.0),
                size_level=seen.size_level, score=seen.score, **events)
        flow = self.flow.update(frame.image, frame.episode, frame.frame_seq)
        field = msgs.FlowField(t=frame.t, seq=0, frame_seq=frame.frame_seq,
                               vectors=flow.vectors, sad=flow.sad, valid=flow.valid,
                               centers=flow.centers)
        obstacles = None
        if self.detector is not None:
            box = None
            if seen is not None and seen.found:
                box = (seen.x - seen.size / 2, seen.y - seen.size / 2, seen.size, seen.size)
            # §4.3(a): the expected field is the one of the action that moved the robot here
            action = frame.action if flow.valid.any() and frame.action >= 0 else None
            c = self.detector.update(frame.image, flow.vectors, flow.valid,
                                                       action, box)
            obstacles = msgs.ObstacleCandidates(
                t=frame.t, seq=0, frame_seq=frame.frame_seq, boxes=c.boxes, scores=c.scores,
                base=c.base, memory=c.memory, motion=c.motion,
                windows=self.detector.centers[c.flagged].astype(np.float32),
                sighted=sighted(self.detector), **events)
        return Seen(target, field, obstacles, complaints)

    def _point(self, frame: msgs.Frame) -> tuple[tuple[str, str], ...]:
        """The operator's one pointing in this episode (an empty box: not in view)."""
        if frame.box.size == 0:
            return ()
        if frame.box.size != 4:
            return (("operator", f"frame {frame.frame_seq} points with a box of "
                                 f"{frame.box.size} numbers, not x, y, w, h"),)
        try:
            self.target.select(frame.image, tuple(float(v) for v in frame.box))
        except ValueError as exc:
            return (("select", f"cannot select the target: {exc}"),)
        return ()


class TrackerOnBus:
    """The tracker's step on the step contract (``roboinfant.runtime.step``): camera/frame in, the
    frame's outputs into the outbox in order, a bad pointing's complaint as a rate-limited
    note. ``core`` is the ``TrackerStep`` the lab's pixel pipelines run."""

    inputs = ("camera/frame",)

    def __init__(self, core: TrackerStep) -> None:
        self.core, self.out = core, Outbox()
        self.outputs = core.outputs

    def __call__(self, inputs: Inputs, now: float = 0.0) -> None:
        """One frame's target observation, flow field and obstacle candidates."""
        seen = self.core(part(inputs, "camera/frame", msgs.Frame))
        for kind, text in seen.complaints:
            self.out.say("warning", text, kind)
        for stream, msg in seen.messages():
            self.out.put(stream, msg)
