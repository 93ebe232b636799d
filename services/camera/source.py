"""The camera's source and its pace: OpenCV's capture of a device, file or URL, opened again
after it ends or is lost (``--on-end wait``), and its pictures at the source's rate. I/O, pulled
by the runner's thread (``runtime.step.run_source``) for the camera's step."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Iterator
from dataclasses import dataclass

import cv2
import numpy as np

from roboinfant.camera.core import CameraConfig


def open_source(source: str) -> cv2.VideoCapture:
    """OpenCV's capture of a device number, device path, file or URL (maybe not opened)."""
    return cv2.VideoCapture(int(source) if source.isdigit() else source)


@dataclass(frozen=True)
class Picture:
    """One picture as the source read it: its number from 0 and its time at the source's rate
    (s)."""

    k: int
    t: float
    image: np.ndarray


class Source:
    """The capture (None while it is not open) and the pictures read from it so far."""

    def __init__(self, cfg: CameraConfig, cap: cv2.VideoCapture | None,
                 log: logging.Logger) -> None:
        self.cfg, self.cap, self.log = cfg, cap, log
        self.k = 0

    def pictures(self, stop: threading.Event) -> Iterator[Picture]:
        """Read pictures at the source's pace until ``stop`` is set or, with ``--on-end stop``,
        the source ends (the generator then ends with ``stop`` unset: the work is done)."""
        cfg, t0 = self.cfg, None
        while not stop.is_set():
            c = self.cap
            if c is None:
                if stop.wait(1.0):
                    return
                c = open_source(cfg.source)
                if not c.isOpened():
                    c.release()
                    continue
                self.log.info("--source %s: open", cfg.source)
                self.cap, t0 = c, None
            fps = cfg.fps or c.get(cv2.CAP_PROP_FPS) or 30.0
            ok, picture = c.read()
            if not ok:
                c.release()
                self.cap = None
                if cfg.on_end == "stop":
                    self.log.info("--source %s: ended after %d frames; stopping", cfg.source,
                                  self.k)
                    return
                self.log.warning("--source %s: ended or lost after %d frames; waiting for it",
                                 cfg.source, self.k)
                continue
            if t0 is None:
                t0 = time.monotonic() - self.k / fps
            delay = t0 + self.k / fps - time.monotonic()
            if delay > 0 and stop.wait(delay):  # the source's pace, not a readiness
                return
            yield Picture(self.k, self.k / fps, picture)
            self.k += 1

    def release(self) -> None:
        """Close the capture."""
        if self.cap is not None:
            self.cap.release()
            self.cap = None
