"""The camera's source and its pace: OpenCV's capture of a device, file or URL, opened again
after it ends or is lost (``--on-end wait``), and each picture as a Frame at the source's rate
(frame 0 carries the operator's box). I/O, run by the node's worker thread."""

from __future__ import annotations

import logging
import threading
import time
from collections.abc import Callable

import cv2

from roboinfant.camera.core import CameraConfig, parse_box, to_frame
from roboinfant.messages import msgs


def open_source(source: str) -> cv2.VideoCapture:
    """OpenCV's capture of a device number, device path, file or URL (maybe not opened)."""
    return cv2.VideoCapture(int(source) if source.isdigit() else source)


class Source:
    """The capture (None while it is not open) and the frames read from it so far."""

    def __init__(self, cfg: CameraConfig, cap: cv2.VideoCapture | None,
                 log: logging.Logger) -> None:
        self.cfg, self.cap, self.log = cfg, cap, log
        self.box = parse_box(cfg.box)
        self.k = 0

    def run(self, stop: threading.Event, put: Callable[[msgs.Frame], None]) -> bool:
        """Read and ``put`` frames at the source's pace until ``stop`` is set (False) or, with
        ``--on-end stop``, the source ends (True: the work is done)."""
        cfg, t0 = self.cfg, None
        while not stop.is_set():
            c = self.cap
            if c is None:
                if stop.wait(1.0):
                    return False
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
                    return True
                self.log.warning("--source %s: ended or lost after %d frames; waiting for it",
                                 cfg.source, self.k)
                continue
            if t0 is None:
                t0 = time.monotonic() - self.k / fps
            delay = t0 + self.k / fps - time.monotonic()
            if delay > 0 and stop.wait(delay):  # the source's pace, not a readiness
                return False
            first = self.k == 0
            put(msgs.Frame(t=self.k / fps, seq=0, frame_seq=self.k, episode=0,
                           image=to_frame(picture, cfg.width, cfg.height),
                           pointed=first and self.box.size == 4,
                           box=self.box if first else self.box[:0]))
            self.k += 1
        return False

    def release(self) -> None:
        """Close the capture."""
        if self.cap is not None:
            self.cap.release()
            self.cap = None
