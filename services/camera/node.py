"""Camera adapter: no input; camera/frame out at the source's rate (the realtime clock), as
world_sim's stand-in (its identity, token and stream: the tracker cannot tell them apart).

A worker thread reads the source and publishes under the node's lock. A source that cannot be
opened, or that ends, gives one line; ``--on-end stop`` then stops the service (exit 0 when a
file ends, a configuration error when it never opened), ``wait`` tries again every second.
"""

from __future__ import annotations

import threading
import time

import cv2

from roboinfant import bus, msgs
from roboinfant.camera.core import CameraConfig, is_device, parse_box, to_frame


def open_source(source: str) -> cv2.VideoCapture:
    """OpenCV's capture of a device number, device path, file or URL (maybe not opened)."""
    return cv2.VideoCapture(int(source) if source.isdigit() else source)


def setup(node: bus.Node, cfg: CameraConfig) -> None:
    """Open the source (ValueError naming it if it cannot be, with --on-end stop) and start the
    thread that publishes its frames."""
    pub = node.publisher("camera/frame")
    box = parse_box(cfg.box)
    cap = open_source(cfg.source)
    if not cap.isOpened():
        cap.release()
        if cfg.on_end == "stop":
            raise ValueError(f"--source {cfg.source}: cannot open it"
                             + (" (no such device?)" if is_device(cfg.source) else ""))
        node.log.warning("--source %s: cannot open it; trying again every second", cfg.source)
        cap = None
    state = {"cap": cap, "k": 0}
    live = node.watch_liveliness()

    def run() -> None:
        # frame 0 carries the pointing: its readers first (woken by their tokens)
        missing = live.wait(cfg.wait_for, timeout=60.0, stop=node.stop_event)
        if node.stop_event.is_set():
            return
        if missing:
            node.log.warning("starting without %s", ", ".join(sorted(missing)))
        t0 = None
        while not node.stop_event.is_set():
            c = state["cap"]
            if c is None:
                if node.stop_event.wait(1.0):
                    return
                c = open_source(cfg.source)
                if not c.isOpened():
                    c.release()
                    continue
                node.log.info("--source %s: open", cfg.source)
                state["cap"], t0 = c, None
            fps = cfg.fps or c.get(cv2.CAP_PROP_FPS) or 30.0
            ok, picture = c.read()
            if not ok:
                c.release()
                state["cap"] = None
                if cfg.on_end == "stop":
                    node.log.info("--source %s: ended after %d frames; stopping", cfg.source,
                                  state["k"])
                    node.finished = True  # the service's exit says so: not to be restarted
                    node.stop_event.set()
                    return
                node.log.warning("--source %s: ended or lost after %d frames; waiting for it",
                                 cfg.source, state["k"])
                continue
            k = state["k"]
            if t0 is None:
                t0 = time.monotonic() - k / fps
            due = t0 + k / fps
            delay = due - time.monotonic()
            if delay > 0 and node.stop_event.wait(delay):  # the source's pace, not a readiness
                return
            image = to_frame(picture, cfg.width, cfg.height)
            first = k == 0
            frame = msgs.Frame(t=k / fps, seq=0, frame_seq=k, episode=0, image=image,
                               pointed=first and box.size == 4, box=box if first else box[:0])
            node.locked(lambda f=frame: pub.put(f))
            state["k"] = k + 1

    worker = threading.Thread(target=run, daemon=True, name="camera")
    worker.start()

    def close() -> None:
        worker.join(timeout=2.0)
        if state["cap"] is not None:
            state["cap"].release()

    node.on_close(close)
