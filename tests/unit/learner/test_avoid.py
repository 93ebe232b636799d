"""Avoidance derived from obstacle tracking and the action categories (§4.3(b))."""

import numpy as np
import pytest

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


@pytest.mark.parametrize("rule", ["paper", "detour"])
def test_youth_node_pairs_each_frame_and_proposes_both(youth_policy_file, rule):
    from roboinfant.learner import node as learner_node
    from roboinfant.learner.settings import LearnerConfig
    from roboinfant.messages import msgs
    from roboinfant.runtime.testing import FakeNode
    node = FakeNode("learner")
    learner_node.setup(node, LearnerConfig(mode="youth", policy=youth_policy_file,
                                           youth_rule=rule))
    h = dict(t=0.0, seq=0)
    assert node.subscriptions == {"tracker/target", "tracker/obstacles"}  # no sim/event
    # paper: a very wide box; detour: a remembered obstacle straight in the way (the box
    # alone would not do)
    boxes = np.array([[100, 0, 150, 120]] if rule == "paper" else [[150, 0, 20, 20]],
                     np.float32)
    memory = np.array([[1.5, 0.0, 0.2, 0]] if rule == "detour" else np.zeros((0, 4)),
                      np.float32)
    big = msgs.ObstacleCandidates(**h, frame_seq=0, boxes=boxes, scores=np.ones(1, np.float32),
                                  memory=memory, episode=0, pointed=True)
    node.feed("tracker/obstacles", big)
    assert not node.sent["behavior/avoid"]  # in an episode: waits for the target as well
    node.feed("tracker/target", msgs.TargetObservation(
        **h, frame_seq=0, found=True, lost_side="none", x=160.0, y=40.0, size=36.0,
        size_level=0, score=0.1, episode=0, pointed=True))  # the episode's first frame
    avoid_p, pursuit_p = node.sent["behavior/avoid"][-1], node.sent["behavior/pursuit"][-1]
    assert avoid_p.frame_seq == pursuit_p.frame_seq == 0
    assert avoid_p.active  # a 150 px candidate is very large; a remembered one in the way
    sent = len(node.sent["behavior/avoid"])
    for k in range(1, 200):  # halves never completed: nothing is proposed for them
        node.feed("tracker/target", msgs.TargetObservation(
            **h, frame_seq=10**6 + k, found=False, lost_side="left", x=0.0, y=0.0, size=0.0,
            size_level=0, score=1.0))
    assert len(node.sent["behavior/avoid"]) == sent
    node.close()


def test_avoid_reads_only_learned_values():
    """An action never tried in a state keeps Q's initial 0: it is unknown, not the least
    tracking-like, and the rule skips it."""
    c = _coeffs()
    labels = avoid.categories(c)
    q = np.full(25, 0.5)
    q[3] = 0.9
    q[20] = 0.2
    q[15] = 0.0  # never tried
    known = np.ones(25, bool)
    known[15] = False
    assert avoid.avoid_action(q, labels, c) == 15
    assert avoid.avoid_action(q, labels, c, known) == 20
    assert avoid.avoid_action(q, labels, c, np.zeros(25, bool)) == avoid.STOP_ACTION


def test_avoid_table_backs_off_to_the_situation_of_a_rarely_seen_state():
    """A state with learned values in under two categories reads its situation's values: the
    same obstacle view, averaged over previous actions by visits."""
    c = _coeffs()
    labels = avoid.categories(c)
    n = 2300
    q = np.zeros((n, 25))
    visits = np.zeros((n, 25), int)
    sit = 7  # states 175 .. 199 share situation 7
    rich = sit * 25 + 4
    q[rich] = 0.5
    q[rich, 3], q[rich, 20] = 0.9, 0.1
    visits[rich] = 10
    poor = sit * 25 + 9  # only the tracking action was tried here
    q[poor, 3] = 0.8
    visits[poor, 3] = 5
    table = avoid.avoid_table(q, labels, c, visits)
    assert table[rich] == 20
    assert table[poor] == 20  # from the situation: 0.1 stays the lowest learned value
    assert table[0] == avoid.STOP_ACTION  # nothing learned at all


def test_youth_file_keeps_the_tracking_visits_and_refuses_bad_ones(youth_policy_file, tmp_path):
    import dataclasses

    from roboinfant.learner import youth
    pol = youth.load(youth_policy_file)
    assert pol.visits is not None and pol.visits.shape == (2300, 25)
    again = youth.load(youth_policy_file)
    assert np.array_equal(again.visits, pol.visits)
    bad = tmp_path / "bad.npz"
    youth.save(str(bad), dataclasses.replace(pol, visits=np.zeros((3, 25), np.int64)))
    with pytest.raises(ValueError, match="bad.npz: visits of shape"):
        youth.load(str(bad))
