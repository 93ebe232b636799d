"""Avoidance derived from obstacle tracking and the action categories (§4.3(b))."""

import numpy as np

from roboinfant.learner import avoid


def _coeffs():
    """Four clear groups of (a1, a2): forward, spin left, spin right, backward."""
    rng = np.random.default_rng(0)
    centres = np.array([[0, 10], [-10, 0], [10, 0], [0, -10]], float)
    pts = np.repeat(centres, [7, 6, 6, 6], axis=0) + rng.normal(0, 0.5, (25, 2))
    return pts


def test_four_categories():
    labels = avoid.categories(_coeffs())
    groups = [set(labels[a:b]) for a, b in ((0, 7), (7, 13), (13, 19), (19, 25))]
    assert all(len(g) == 1 for g in groups) and len(set.union(*groups)) == 4
    assert np.array_equal(labels, avoid.categories(_coeffs()))  # deterministic


def test_avoid_picks_the_least_tracking_value_outside_the_trackers_category():
    c = _coeffs()
    labels = avoid.categories(c)
    q = np.full(25, 0.5)
    q[3] = 0.9  # tracking drives forward (category of 0..6)
    q[1] = 0.0  # lowest overall, but in the tracker's own category: not allowed
    q[20] = 0.1  # lowest outside it
    assert avoid.avoid_action(q, labels, c) == 20
    q[15] = 0.1  # a tie: the one farther from the tracking action in (a1, a2) wins
    far = max((15, 20), key=lambda a: np.linalg.norm(c[a] - c[3]))
    assert avoid.avoid_action(q, labels, c) == far
    table = avoid.avoid_table(np.vstack([q, q]), labels, c)
    assert table.tolist() == [far, far]


def test_youth_node_pairs_each_frame_and_proposes_both(youth_policy_file):
    from roboinfant import msgs
    from roboinfant.learner import node as learner_node
    from roboinfant.learner.core import LearnerConfig
    from roboinfant.testing import FakeNode
    node = FakeNode("learner")
    learner_node.setup(node, LearnerConfig(mode="youth", policy=youth_policy_file))
    h = dict(t=0.0, seq=0)
    node.feed("sim/event", msgs.SimEvent(**h, frame_seq=0, kind="operator", episode=0,
                                         detail=""))
    big = msgs.ObstacleCandidates(**h, frame_seq=0, boxes=np.array([[100, 0, 150, 120]],
                                                                    np.float32),
                                  scores=np.ones(1, np.float32))
    node.feed("tracker/obstacles", big)
    assert not node.sent["behavior/avoid"]  # in an episode: waits for the target as well
    node.feed("tracker/target", msgs.TargetObservation(
        **h, frame_seq=0, found=True, lost_side="none", x=160.0, y=40.0, size=36.0,
        size_level=0, score=0.1))
    avoid_p, pursuit_p = node.sent["behavior/avoid"][-1], node.sent["behavior/pursuit"][-1]
    assert avoid_p.frame_seq == pursuit_p.frame_seq == 0
    assert avoid_p.active  # a 150 px candidate is very large
    sent = len(node.sent["behavior/avoid"])
    for k in range(1, 200):  # halves never completed: nothing is proposed for them
        node.feed("tracker/target", msgs.TargetObservation(
            **h, frame_seq=10**6 + k, found=False, lost_side="left", x=0.0, y=0.0, size=0.0,
            size_level=0, score=1.0))
    assert len(node.sent["behavior/avoid"]) == sent
    node.close()
