"""The camera's step: each picture its source reads as the tracker's frame (frame 0 carries the
operator's box round the target), on the step contract as a source step
(``runtime.step.SourceStep``): no input stream, its source pulled by the runner."""

from __future__ import annotations

import threading
from collections.abc import Iterator

from roboinfant.camera.core import CameraConfig, parse_box, to_frame
from roboinfant.camera.source import Picture, Source
from roboinfant.messages import msgs
from roboinfant.runtime.outbox import Outbox


class CameraStep:
    """camera/frame out, one per picture of ``source``, at its time and number."""

    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ("camera/frame",)

    def __init__(self, cfg: CameraConfig, source: Source) -> None:
        self.cfg, self.source = cfg, source
        self.box = parse_box(cfg.box)
        self.watches = tuple(cfg.wait_for)  # frame 0 carries the pointing: its readers first
        self.out = Outbox()

    def pull(self, stop: threading.Event) -> Iterator[Picture]:
        """The source's pictures, at its pace."""
        return self.source.pictures(stop)

    def take(self, picture: Picture, now: float) -> None:
        """The picture as the tracker's frame (grey, the asked size); the first with the box."""
        first = picture.k == 0
        self.out.put("camera/frame", msgs.Frame(
            t=picture.t, seq=0, frame_seq=picture.k, episode=0,
            image=to_frame(picture.image, self.cfg.width, self.cfg.height),
            pointed=first and self.box.size == 4, box=self.box if first else self.box[:0]))
