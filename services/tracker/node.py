"""Tracker adapter: camera/frame in, tracker/flow out."""

from __future__ import annotations

import numpy as np

from roboinfant import bus, msgs
from roboinfant.tracker.core import FlowTracker, TrackerConfig, compute_flow


def setup(node: bus.Node, cfg: TrackerConfig) -> None:
    """Subscribe to frames; publish one flow field per frame."""
    tracker = FlowTracker(cfg)
    warm = np.zeros((240, 320), np.uint8)
    compute_flow(cfg, warm, warm)  # load the compiled kernel before the first frame arrives
    pub = node.publisher("tracker/flow")

    def on_frame(frame: msgs.Frame) -> None:
        flow = tracker.update(frame.image, frame.episode, frame.frame_seq)
        pub.put(msgs.FlowField(t=frame.t, seq=0, frame_seq=frame.frame_seq,
                               vectors=flow.vectors, sad=flow.sad, valid=flow.valid,
                               centers=flow.centers))

    node.subscribe("camera/frame", on_frame)
