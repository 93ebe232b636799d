"""Tracker adapter: camera/frame in (a frame carries its causes); tracker/target, tracker/flow
and (with --model) tracker/obstacles out, each carrying its frame's episode and events. Its step
(``step.TrackerOnBus`` round ``step.TrackerStep``, which the lab's pixel pipelines run) on the
node."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from roboinfant.runtime import bus
from roboinfant.runtime.step import run_step
from roboinfant.science.actions import CAMERA_HEIGHT, CAMERA_WIDTH
from roboinfant.tracker import correlation
from roboinfant.tracker.core import TrackerConfig, compute_flow
from roboinfant.tracker.step import TrackerOnBus, TrackerStep


def warm(cfg: TrackerConfig) -> None:
    """Load the compiled kernels (before the first frame arrives)."""
    blank = np.zeros((CAMERA_HEIGHT, CAMERA_WIDTH), np.uint8)
    compute_flow(cfg, blank, blank)
    correlation.warm_up()


def setup(node: bus.Node, cfg: TrackerConfig) -> Callable[[], None] | None:
    """One target observation, one flow field and (with a model) one set of obstacle
    candidates per frame, each from that frame alone."""
    step = TrackerOnBus(TrackerStep(cfg))
    warm(cfg)
    return run_step(node, step)
