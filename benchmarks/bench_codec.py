"""codec: a lockstep step's messages encoded and decoded by ``msgs`` (every field checked, the
arrays built over the bytes) against msgpack-python packing and unpacking the same wire maps
(no checks, no arrays): µs for the whole mix, best of several rounds.

The mix is what one babyhood step sends: a 320x240 Frame, its FlowField (12x16 blocks), the
babbler's BehaviorProposal, the arbiter's Action, the motor's WheelCommand and the SimTruth.
"""

from __future__ import annotations

import sys

import msgpack
import numpy as np

from benchmarks.common import best_time, interleaved, report
from roboinfant.messages import msgs


def step_messages() -> list[msgs.Message]:
    """One babyhood step's messages, as the services send them."""
    rng = np.random.default_rng(0)
    h = dict(t=1.25, seq=40, frame_seq=40)
    return [
        msgs.Frame(**h, episode=0, image=rng.integers(0, 256, (240, 320), dtype=np.uint8)),
        msgs.FlowField(**h, vectors=rng.normal(size=(12, 16, 2)).astype(np.float32),
                       sad=rng.integers(0, 9999, (12, 16)).astype(np.int32),
                       valid=rng.random((12, 16)) > 0.3,
                       centers=rng.random((12, 16, 2)).astype(np.float32)),
        msgs.BehaviorProposal(**h, behavior="babble", action=7,
                              values=np.zeros(25, np.float32), active=True),
        msgs.Action(**h, action=7, source="babble"),
        msgs.WheelCommand(**h, action=7, omega_r=4.0, omega_l=-2.0, reason="action"),
        msgs.SimTruth(**h, episode=0, pose=np.array([1.0, 2.0, 0.5]),
                      velocity=np.array([0.1, 0.2]), wheels=np.array([3.0, 4.0]), env="empty",
                      target=np.zeros(0), target_box=np.zeros(0, np.float32),
                      obstacles=np.zeros((0, 4)), obstacle_boxes=np.zeros((0, 4), np.float32),
                      collisions=0),
    ]


def main() -> int:
    mix = step_messages()
    wire = [msgs.encode(m) for m in mix]
    maps = [msgpack.unpackb(b) for b in wire]
    types = [type(m) for m in mix]

    def ours() -> None:
        for m, cls in zip(mix, types, strict=True):
            msgs.decode(msgs.encode(m, seq=41), cls)

    def plain() -> None:
        for raw in maps:
            msgpack.unpackb(msgpack.packb(raw, use_bin_type=True))

    for m, b in zip(mix, wire, strict=True):  # the same bytes as msgpack writes
        assert msgs.encode(m) == msgpack.packb(msgpack.unpackb(b), use_bin_type=True)
    t_ours, t_plain = interleaved(lambda: 1e6 * best_time(ours, repeat=3, number=200),
                                  lambda: 1e6 * best_time(plain, repeat=3, number=200))
    report("codec", t_ours, t_plain, "us/step", higher_is_better=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
