"""Tracker adapter: camera/frame in (a frame carries its causes); tracker/target, tracker/flow
and (with --model) tracker/obstacles out, each carrying its frame's episode and events. A runner
round the tracker's step (``step.TrackerStep``), which the lab's pixel pipelines also run."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from roboinfant import bus, msgs
from roboinfant.actions import CAMERA_HEIGHT, CAMERA_WIDTH
from roboinfant.tracker import correlation
from roboinfant.tracker.core import TrackerConfig, compute_flow
from roboinfant.tracker.step import TrackerStep


def warm(cfg: TrackerConfig) -> None:
    """Load the compiled kernels (before the first frame arrives)."""
    blank = np.zeros((CAMERA_HEIGHT, CAMERA_WIDTH), np.uint8)
    compute_flow(cfg, blank, blank)
    correlation.warm_up()


def setup(node: bus.Node, cfg: TrackerConfig) -> Callable[[], None] | None:
    """One target observation, one flow field and (with a model) one set of obstacle
    candidates per frame, each from that frame alone."""
    step = TrackerStep(cfg)
    warm(cfg)
    pubs = {stream: node.publisher(stream) for stream in step.outputs}

    def on_frame(frame: msgs.Frame) -> None:
        seen = step(frame)
        for kind, text in seen.complaints:
            node.bad_log.warning(kind, text)
        for stream, msg in seen.messages():
            pubs[stream].put(msg)

    node.subscribe("camera/frame", on_frame)
    return None
