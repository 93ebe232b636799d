"""The robot's-eye view from a recording: each camera frame with the tracker's flow arrows, the
target box and the obstacle candidates drawn; as a strip of stills (Fig. 9) or a video (OpenCV):
MP4 for desktop players, WebM for browsers.
"""

from __future__ import annotations

import contextlib
import os
import sys
from collections.abc import Iterator
from dataclasses import dataclass

import cv2
import numpy as np

from roboinfant.messages import msgs, topics
from roboinfant.recording import record
from roboinfant.science.drawing import DRAWING

STREAMS = ("camera/frame", "tracker/flow", "tracker/target", "tracker/obstacles")


@dataclass
class View:
    """What the robot saw at one frame and what its tracker made of it."""

    frame: msgs.Frame
    flow: msgs.FlowField | None = None
    target: msgs.TargetObservation | None = None
    obstacles: msgs.ObstacleCandidates | None = None


def views(path: str, robot: str = topics.DEFAULT_ROBOT, start: float = 0.0,
          end: float | None = None, rec: record.Recording | None = None) -> Iterator[View]:
    """Frames of a recording in order, each with the tracker's messages for it, between
    ``start`` and ``end`` seconds of sim time (a frame with an empty image left out);
    RecordingError when the file is not MCAP, and a damaged place skipped and noted in
    ``rec.damage``."""
    keys = [record.stream_key(s, robot) for s in STREAMS]
    by_seq: dict[int, View] = {}
    order: list[int] = []
    for _ch, m in record.messages(path, keys, rec):
        try:
            msg = msgs.decode(m.data)
        except msgs.MessageError:
            continue
        if isinstance(msg, msgs.Frame):
            if msg.t < start or (end is not None and msg.t > end) or not msg.image.size:
                continue  # (an empty image has nothing to show)
            by_seq[msg.frame_seq] = View(msg)
            order.append(msg.frame_seq)
            continue
        v = by_seq.get(msg.frame_seq)
        if v is None:
            continue
        if isinstance(msg, msgs.FlowField):
            v.flow = msg
        elif isinstance(msg, msgs.TargetObservation):
            v.target = msg
        elif isinstance(msg, msgs.ObstacleCandidates):
            v.obstacles = msg
    for seq in order:
        yield by_seq[seq]


FAR = 1 << 20  # px: where a drawn point is put when it is farther off the picture


def _pt(scale: int, x: float, y: float) -> tuple[int, int]:
    """A picture point of image coordinates, held within +-FAR (OpenCV draws with 32-bit
    integers: a box a million pixels off is drawn off the picture, not an error)."""
    return (int(min(max(scale * float(x), -FAR), FAR)),
            int(min(max(scale * float(y), -FAR), FAR)))


def annotate(v: View, scale: int = 2) -> np.ndarray:
    """A BGR picture of one view: flow arrows (green), target box (yellow), obstacle
    candidates (red) with where they meet the floor (magenta), and the obstacle memory's top
    view (lower right)."""
    img = cv2.cvtColor(cv2.resize(v.frame.image, None, fx=scale, fy=scale,
                                  interpolation=cv2.INTER_NEAREST), cv2.COLOR_GRAY2BGR)
    if v.flow is not None:
        c, d, ok = v.flow.centers.reshape(-1, 2), v.flow.vectors.reshape(-1, 2), \
            v.flow.valid.reshape(-1)
        for (x, y), (dx, dy), good in zip(c, d, ok, strict=True):
            if good:
                cv2.arrowedLine(img, _pt(scale, x, y), _pt(scale, x + 3 * dx, y + 3 * dy),
                                (0, 220, 0), 1, tipLength=0.3)
    if v.obstacles is not None:
        for x, y, w, h in v.obstacles.boxes:
            cv2.rectangle(img, _pt(scale, x, y), _pt(scale, x + w, y + h), (0, 0, 255), 2)
        for (x, _y, w, _h), base in zip(v.obstacles.boxes, v.obstacles.base, strict=False):
            if base >= 0:  # where it meets the floor
                cv2.line(img, _pt(scale, x, base), _pt(scale, x + w, base), (255, 0, 255), 2)
        memory_panel(img, v.obstacles.memory)
    if v.target is not None and v.target.found:
        t, r = v.target, v.target.size / 2
        cv2.rectangle(img, _pt(scale, t.x - r, t.y - r), _pt(scale, t.x + r, t.y + r),
                      (0, 220, 255), 2)
    cv2.putText(img, f"frame {v.frame.frame_seq}  episode {v.frame.episode}", (6, 18),
                cv2.FONT_HERSHEY_SIMPLEX, 0.5, (255, 255, 255), 1, cv2.LINE_AA)
    return img


PANEL = 110  # px, the memory's top view (robot-centred, x ahead up, y left to the left)
PANEL_SCALE = 14.0  # px per camera height in it


def memory_panel(img: np.ndarray, memory: np.ndarray) -> None:
    """Draw the remembered obstacles (floor centre, radius, age) in a top view in the picture's
    lower right corner, the robot at its bottom centre: fresh ones bright, old ones dim."""
    h, w = img.shape[:2]
    if h < PANEL + 4 or w < PANEL + 4:
        return
    x0, y0 = w - PANEL - 2, h - PANEL - 2
    img[y0:y0 + PANEL, x0:x0 + PANEL] //= 3
    cx, cy = x0 + PANEL // 2, y0 + PANEL - 14
    cv2.circle(img, (cx, cy), int(DRAWING.footprint * PANEL_SCALE), (200, 200, 200), 1)  # bumper
    for mx, my, mr, age in np.asarray(memory, float).reshape(-1, 4):
        if not (np.isfinite(mx) and np.isfinite(my)):
            continue
        px, py = cx - PANEL_SCALE * my, cy - PANEL_SCALE * mx
        if not (x0 <= px < x0 + PANEL and y0 <= py < y0 + PANEL):
            continue
        shade = int(255 - min(age, 300) / 300 * 180)
        cv2.circle(img, (int(px), int(py)), max(int(PANEL_SCALE * mr), 2), (shade, 0, shade), 2)
    cv2.putText(img, "memory", (x0 + 4, y0 + 12), cv2.FONT_HERSHEY_SIMPLEX, 0.35,
                (255, 255, 255), 1, cv2.LINE_AA)


# The container names the codec. Browsers play VP8 in WebM but not OpenCV's mp4v (MPEG-4
# Part 2), and opencv-python-headless's FFmpeg has no H.264 encoder; VP9 in MP4 plays too but
# encodes 5x slower than VP8 here. So: .webm for the report (browsers), .mp4 for desktop players.
CODECS = {".mp4": "mp4v", ".webm": "VP80"}


def codec_for(path: str) -> str:
    """The OpenCV fourcc for a video file's suffix; ValueError naming the file otherwise."""
    suffix = os.path.splitext(path)[1].lower()
    if suffix not in CODECS:
        raise ValueError(f"{path}: a video is .mp4 (mp4v, desktop players) or .webm (VP8, "
                         "browsers)")
    return CODECS[suffix]


@contextlib.contextmanager
def _quiet_stderr() -> Iterator[None]:
    """Silence file descriptor 2 (OpenCV's FFmpeg prints there, below Python) for a moment."""
    sys.stderr.flush()
    saved, null = os.dup(2), os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(null, 2)
        yield
    finally:
        os.dup2(saved, 2)
        os.close(saved)
        os.close(null)


def fit_into(pic: np.ndarray, w: int, h: int) -> np.ndarray:
    """``pic`` scaled to fit inside w x h, its aspect kept, centred on black."""
    ph, pw = pic.shape[:2]
    k = min(w / pw, h / ph)
    nw, nh = max(int(round(pw * k)), 1), max(int(round(ph * k)), 1)
    out = np.zeros((h, w) + pic.shape[2:], pic.dtype)
    x0, y0 = (w - nw) // 2, (h - nh) // 2
    out[y0:y0 + nh, x0:x0 + nw] = cv2.resize(pic, (nw, nh), interpolation=cv2.INTER_AREA)
    return out


def write_video(path: str, pictures: Iterator[np.ndarray], fps: float = 30.0
                ) -> tuple[int, int]:
    """Write BGR pictures as MP4 (mp4v) or WebM (VP8), by ``path``'s suffix, at the first
    picture's size (a video has one: pictures of another size are fitted into it); the number
    of frames, and how many of them were fitted."""
    codec = codec_for(path)
    writer = None
    n = fitted = 0
    try:
        for pic in pictures:
            if writer is None:
                h, w = pic.shape[:2]
                with _quiet_stderr():  # FFmpeg's note that WebM ignores codec tags
                    writer = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*codec), fps, (w, h))
                if not writer.isOpened():
                    raise OSError(f"OpenCV cannot write {path}")
            if pic.shape[:2] != (h, w):
                pic = fit_into(pic, w, h)
                fitted += 1
            writer.write(pic)
            n += 1
    finally:
        if writer is not None:
            writer.release()
    return n, fitted


def strip(vs: list[View], path: str, count: int = 4) -> str:
    """Fig. 9: ``count`` views spread over ``vs``, side by side, written as a PNG."""
    if not vs:
        raise ValueError("no frames to draw")
    pick = [vs[int(i)] for i in np.linspace(0, len(vs) - 1, min(count, len(vs)))]
    cv2.imwrite(path, np.hstack([annotate(v, scale=1) for v in pick]))
    return path
