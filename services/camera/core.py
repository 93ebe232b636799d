"""The camera's settings and its pure core: a captured picture as the tracker's frame."""

from __future__ import annotations

import os
from dataclasses import dataclass

import cv2
import numpy as np

from roboinfant.runtime.config import doc
from roboinfant.science.actions import CAMERA_HEIGHT, CAMERA_WIDTH


@dataclass
class CameraConfig:
    """Camera service settings."""

    source: str = doc("what to capture: a device number (0), a device path (/dev/video0), a "
                      "video file or a stream URL", "0")
    width: int = doc("frame width the tracker gets, px", CAMERA_WIDTH)
    height: int = doc("frame height the tracker gets, px", CAMERA_HEIGHT)
    fps: float = doc("frames per second to publish; 0: the source's own rate (30 if it says "
                     "none)", 0.0)
    box: str = doc("the operator's box round the target in the first frame, 'x,y,w,h' px; "
                   "empty: no target pointed out", "")
    wait_for: tuple[str, ...] = doc("services that must be alive before frame 0, which carries "
                                    "the operator's box (up to 60 s)", ("tracker",))
    on_end: str = doc("when the source is missing, unreadable or ends: stop, or wait (try "
                      "again every second)", "stop")

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if not (16 <= self.width <= 4096 and 16 <= self.height <= 4096):
            raise ValueError("--width and --height must be in 16..4096")
        if not 0 <= self.fps <= 1000:
            raise ValueError("--fps must be in 0..1000 (0: the source's)")
        if self.on_end not in ("stop", "wait"):
            raise ValueError(f"--on-end {self.on_end!r}: choose stop or wait")
        parse_box(self.box)
        if (self.on_end == "stop" and not is_device(self.source) and "://" not in self.source
                and not os.path.isfile(self.source)):
            raise ValueError(f"--source {self.source}: no such file or device")


def is_device(source: str) -> bool:
    """A device number or a /dev path (not a file or a URL)."""
    return source.isdigit() or source.startswith("/dev/")


def parse_box(text: str) -> np.ndarray:
    """'x,y,w,h' -> float32 (4,), '' -> (0,); ValueError naming what is wrong."""
    if not text:
        return np.zeros(0, np.float32)
    try:
        box = np.array([float(v) for v in text.split(",")], np.float32)
    except ValueError:
        raise ValueError(f"--box {text!r}: four numbers x,y,w,h") from None
    if box.size != 4 or not np.all(np.isfinite(box)) or box[2] <= 0 or box[3] <= 0:
        raise ValueError(f"--box {text!r}: four numbers x,y,w,h with w, h above 0")
    return box


def to_frame(picture: np.ndarray, width: int, height: int) -> np.ndarray:
    """A captured picture (BGR, BGRA or grey, any size) as a uint8 grey image of the asked
    size, the tracker's input."""
    if picture.ndim == 3:
        code = cv2.COLOR_BGRA2GRAY if picture.shape[2] == 4 else cv2.COLOR_BGR2GRAY
        picture = cv2.cvtColor(picture, code)
    if picture.shape != (height, width):
        picture = cv2.resize(picture, (width, height), interpolation=cv2.INTER_AREA)
    return np.ascontiguousarray(picture, np.uint8)
