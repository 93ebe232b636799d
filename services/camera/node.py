"""Camera adapter: no input; camera/frame out at the source's rate (the realtime clock), as
world_sim's stand-in (its identity, token and stream: the tracker cannot tell them apart).

A worker thread reads the source (``source.Source``) and publishes under the node's lock. A
source that cannot be opened, or that ends, gives one line; ``--on-end stop`` then stops the
service (exit 0 when a file ends, a configuration error when it never opened), ``wait`` tries
again every second.
"""

from __future__ import annotations

import threading

from roboinfant.camera.core import CameraConfig, is_device
from roboinfant.camera.source import Source, open_source
from roboinfant.runtime import bus


def setup(node: bus.Node, cfg: CameraConfig) -> None:
    """Open the source (ValueError naming it if it cannot be, with --on-end stop) and start the
    thread that publishes its frames."""
    pub = node.publisher("camera/frame")
    cap = open_source(cfg.source)
    if not cap.isOpened():
        cap.release()
        if cfg.on_end == "stop":
            raise ValueError(f"--source {cfg.source}: cannot open it"
                             + (" (no such device?)" if is_device(cfg.source) else ""))
        node.log.warning("--source %s: cannot open it; trying again every second", cfg.source)
        cap = None
    source = Source(cfg, cap, node.log)
    live = node.watch_liveliness()

    def run() -> None:
        # frame 0 carries the pointing: its readers first (woken by their tokens)
        missing = live.wait(cfg.wait_for, timeout=60.0, stop=node.stop_event)
        if node.stop_event.is_set():
            return
        if missing:
            node.log.warning("starting without %s", ", ".join(sorted(missing)))
        if source.run(node.stop_event, lambda f: node.locked(lambda: pub.put(f))):
            node.finished = True  # the service's exit says so: not to be restarted
            node.stop_event.set()

    worker = threading.Thread(target=run, daemon=True, name="camera")
    worker.start()

    def close() -> None:
        worker.join(timeout=2.0)
        source.release()

    node.on_close(close)
