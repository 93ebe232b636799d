"""Camera adapter: no input; camera/frame out at the source's rate (the realtime clock), as
world_sim's stand-in (its identity, token and stream: the tracker cannot tell them apart).

The camera's step (``step.CameraStep``) on the step contract, its source pulled by the runner's
thread once the services it waits for are alive. A source that cannot be opened, or that ends,
gives one line; ``--on-end stop`` then stops the service (exit 0 when a file ends, a
configuration error when it never opened), ``wait`` tries again every second.
"""

from __future__ import annotations

from roboinfant.camera.core import CameraConfig, is_device
from roboinfant.camera.source import Source, open_source
from roboinfant.camera.step import CameraStep
from roboinfant.runtime import bus
from roboinfant.runtime.step import run_step


def setup(node: bus.Node, cfg: CameraConfig) -> None:
    """Open the source (ValueError naming it if it cannot be, with --on-end stop) and put the
    camera's step on the node."""
    cap = open_source(cfg.source)
    if not cap.isOpened():
        cap.release()
        if cfg.on_end == "stop":
            raise ValueError(f"--source {cfg.source}: cannot open it"
                             + (" (no such device?)" if is_device(cfg.source) else ""))
        node.log.warning("--source %s: cannot open it; trying again every second", cfg.source)
        cap = None
    source = Source(cfg, cap, node.log)
    run_step(node, CameraStep(cfg, source))
    node.on_close(source.release)  # after the runner's thread is joined
