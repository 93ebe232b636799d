"""Babbling: actions held for their frames, seeded."""

from roboinfant.learner.babble import Babbler


def test_babbler_holds_and_is_seeded():
    a = [Babbler(hold=3, seed=1).next_action() for _ in range(1)]
    b1 = Babbler(hold=3, seed=1)
    seq = [b1.next_action() for _ in range(30)]
    assert seq[:3] == [seq[0]] * 3 and a[0] == seq[0]
    assert len(set(seq)) > 3
    b2 = Babbler(hold=3, seed=1)
    assert [b2.next_action() for _ in range(30)] == seq


def test_the_babble_step_proposes_one_held_action_per_flow_and_joined_steps_get_their_parts():
    import numpy as np

    from roboinfant.learner.babble import BabbleStep
    from roboinfant.messages import msgs
    from roboinfant.runtime.outbox import Outbox
    from roboinfant.runtime.step import Step, run_step
    from roboinfant.runtime.testing import FakeNode

    def flow(k: int) -> msgs.FlowField:
        return msgs.FlowField(t=k / 30, seq=k, frame_seq=k,
                              vectors=np.zeros((7, 7, 2), np.float32),
                              sad=np.zeros((7, 7), np.int32), valid=np.zeros((7, 7), bool),
                              centers=np.zeros((7, 7, 2), np.float32))
    node = FakeNode("learner")
    step = BabbleStep(hold=2, seed=1)
    assert isinstance(step, Step) and run_step(node, step) is None  # no timers: no tick
    for k in range(4):
        node.feed("tracker/flow", flow(k))
    got = node.sent["behavior/babble"]
    assert [p.frame_seq for p in got] == [0, 1, 2, 3] and all(p.active for p in got)
    ref = Babbler(hold=2, seed=1)
    assert [p.action for p in got] == [ref.next_action() for _ in range(4)]

    class Pair:  # two inputs: the runtime joins them by frame before the step sees them
        inputs, outputs = ("tracker/target", "tracker/obstacles"), ()

        def __init__(self) -> None:
            self.out, self.seen = Outbox(), []

        def __call__(self, inputs, now: float) -> None:
            self.seen.append(sorted(inputs))
    joined = FakeNode("learner")
    pair = Pair()
    run_step(joined, pair)
    assert joined.subscriptions == {"tracker/target", "tracker/obstacles"}
    joined.feed("tracker/target", msgs.TargetObservation(
        t=0, seq=0, frame_seq=3, found=False, lost_side="none", x=0.0, y=0.0, size=0.0,
        size_level=0, score=1.0))
    assert pair.seen == []  # half a frame
    joined.feed("tracker/obstacles", msgs.ObstacleCandidates(
        t=0, seq=0, frame_seq=3, boxes=np.zeros((0, 4), np.float32),
        scores=np.zeros(0, np.float32)))
    assert pair.seen == [["tracker/obstacles", "tracker/target"]]
