"""A flow meter: each frame's mean image motion (tracker/flow) on a stream of its own."""

from typing import ClassVar

from roboinfant import api


@api.message
class FlowMean(api.Message):
    """The mean of a frame's valid flow vectors (meter/flow)."""

    TYPE: ClassVar[str] = "meter.FlowMean"
    dx: float = api.field("float", "mean horizontal motion, px")
    dy: float = api.field("float", "mean vertical motion, px")
    valid: int = api.field("int", "vectors it is the mean of", lo=0)


class FlowMeter:
    """tracker/flow in, meter/flow out."""

    inputs = ("tracker/flow",)
    outputs = ("meter/flow",)

    def __init__(self, cfg: object) -> None:
        self.out = api.Outbox()

    def __call__(self, inputs: api.Inputs, now: float) -> None:
        """The mean of the frame's valid vectors (0, 0 when none is valid)."""
        flow = api.part(inputs, "tracker/flow", api.FlowField)
        good = flow.vectors[flow.valid]
        dx, dy = (good.mean(axis=0) if len(good) else (0.0, 0.0))
        self.out.put("meter/flow", FlowMean(t=flow.t, seq=0, frame_seq=flow.frame_seq,
                                            dx=float(dx), dy=float(dy), valid=len(good)))


STEP = FlowMeter
STREAMS = (api.stream("meter/flow", FlowMean, "each frame's mean image motion"),)
