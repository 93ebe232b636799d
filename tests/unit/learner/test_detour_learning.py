"""The learned detour: its memory state, SMDP Q-learning between avoidance's decisions, the
Q table's action only where the designed switch gives avoidance control, and the parents'
graded rooms."""

import math

import numpy as np
import pytest

from roboinfant.learner import detour_learning as dl
from roboinfant.learner.detour import DetourConfig
from roboinfant.science import egomotion
from roboinfant.world_sim import envs, layouts
from roboinfant.world_sim.physics import ROBOT_RADIUS


@pytest.fixture(scope="module")
def geometry(sensorimotor_file):
    return egomotion.from_model(sensorimotor_file)


def test_the_state_tells_bearing_gap_and_ball_apart():
    ahead_near = dl.state(np.array([1.0, 0.0]), 0.9, np.array([3.0, 0.0]))
    left_near = dl.state(np.array([0.5, 0.9]), 0.9, np.array([3.0, 0.0]))
    ahead_far = dl.state(np.array([3.0, 0.0]), 0.9, np.array([3.0, 0.0]))
    no_ball = dl.state(np.array([1.0, 0.0]), 0.9, None)
    assert len({ahead_near, left_near, ahead_far, no_ball}) == 4
    every = {dl.state(np.array([math.cos(b) * d, math.sin(b) * d]), 0.9, t)
             for b in np.linspace(-3.1, 3.1, 40) for d in (0.5, 1.1, 1.6, 2.4, 4.0)
             for t in (None, np.array([1.0, -2.0]), np.array([1.0, 0.0]), np.array([1.0, 2.0]))}
    assert all(0 <= s < dl.N_STATES for s in every) and len(every) > 100


def test_smdp_updates_bootstrap_across_pursuits_decisions_and_pay_the_end():
    q = np.zeros((dl.N_STATES, 25))
    q[7, 3] = 0.5
    lr = dl.SmdpLearner(q, alpha=1.0, gamma=0.9)
    lr.decided(0, 0, (5, 2, 3.0))
    lr.decided(0, 1, None)  # pursuit's decision: time passes, nothing is learned
    lr.decided(0, 3, (7, 3, 2.0))  # three decisions later: Q(5, 2) <- 0.9^3 * max Q(7)
    assert q[5, 2] == pytest.approx(0.9 ** 3 * 0.5)
    lr.ended(0, 4, -1.0)  # the collision one decision after: Q(7, 3) <- -1
    assert q[7, 3] == pytest.approx(-1.0) and not lr.pending
    lr.ended(1, 9, 1.0)  # a robot with nothing pending learns nothing
    assert np.count_nonzero(q) == 2


def test_shaping_pays_the_way_to_the_ball_and_no_more_than_its_potential():
    q = np.zeros((dl.N_STATES, 25))
    lr = dl.SmdpLearner(q, alpha=1.0, gamma=1.0, shaping=0.5)
    lr.decided(0, 0, (1, 0, 3.0))
    lr.decided(0, 1, (2, 0, 2.0))  # one camera height nearer: +0.5
    assert q[1, 0] == pytest.approx(0.5)
    lr.decided(0, 2, (3, 0, 2.5))  # back away: -0.25
    assert q[2, 0] == pytest.approx(-0.25)
    lr.ended(0, 3, 1.0)  # the end's potential is 0: what is left of the way, and the contact
    assert q[3, 0] == pytest.approx(0.5 * 2.5 + 1.0)


def test_the_learned_action_is_the_tables_and_only_while_avoidance_has_control(geometry):
    q = np.zeros((dl.N_STATES, 25))
    d = dl.LearnedDetour(DetourConfig(), geometry, q=q)
    assert d.decide(np.zeros((0, 4)), np.zeros(2), False, 0, 0, 0, 7) == (7, False)
    assert d.chose is None
    mem = np.array([[1.6, 0.3, 0.2, 0]], float)  # in the way straight ahead
    a, active = d.decide(mem, np.zeros(2), False, 0, 0, 0, 7)
    s = d.chose[0]
    assert active and d.chose[:2] == (s, a)
    assert a == 7  # a state never learned: pursuit's action
    forward = dl.forward_actions(geometry)
    assert 0 in forward and not (geometry.tau[forward] <= 0).any()  # forward moves only
    q[s] = 0.0
    q[s, forward[-1]] = 1.0
    q[s, 24] = 5.0  # a backward action is never the detour's, whatever its value
    d2 = dl.LearnedDetour(DetourConfig(), geometry, q=q)
    assert d2.decide(mem, np.zeros(2), False, 0, 0, 0, 7) == (forward[-1], True)
    explore = dl.LearnedDetour(DetourConfig(), geometry, q=q, epsilon=1.0,
                               rng=np.random.default_rng(0), hold=1)
    picks = {explore.decide(mem, np.zeros(2), False, 0, 0, 0, 7)[0] for _ in range(60)}
    assert picks == set(forward.tolist())


def test_an_action_is_kept_while_the_memory_state_stays_the_same(geometry):
    d = dl.LearnedDetour(DetourConfig(), geometry, epsilon=1.0, rng=np.random.default_rng(1),
                         hold=4)
    mem = np.array([[1.6, 0.3, 0.2, 0]], float)
    first = d.decide(mem, np.zeros(2), False, 0, 0, 0, 7)[0]
    assert d.chose is not None
    for _ in range(3):  # the same state: the same action, and no new choice to learn from
        assert d.decide(mem, np.zeros(2), False, 0, 0, 0, 7)[0] == first and d.chose is None
    d.decide(mem, np.zeros(2), False, 0, 0, 0, 7)  # held long enough: chosen anew
    assert d.chose is not None
    d.decide(np.array([[1.2, 0.6, 0.2, 0]], float), np.zeros(2), False, 0, 0, 0, 7)
    assert d.chose is not None  # another state: chosen anew at once


def test_an_action_whose_path_touches_is_vetoed(geometry):
    """What the designed detour knows, each action's predicted touch, vetoes the table: the
    best-valued forward action that would touch a remembered obstacle is refused for the best
    one that would not; where every forward action touches, the designed detour's own way out
    is taken, and no choice is left to learn from."""
    from roboinfant.learner.detour import Detour, paths
    mem = np.array([[1.3, 0.2, 0.2, 0]], float)  # a little left of straight ahead, near
    d = dl.LearnedDetour(DetourConfig(), geometry)
    pred = paths(geometry, np.zeros(2), d.cfg.horizon, d.geometry.lag_or(d.cfg.lag_gain))
    touch = d._gaps(pred, mem[:, :2], mem[:, 2]).min(axis=1) < d.cfg.touch
    forward = dl.forward_actions(geometry)
    bad, good = forward[touch[forward]], forward[~touch[forward]]
    assert len(bad) and len(good)  # straight on touches it, turning away does not
    q = np.zeros((dl.N_STATES, 25))
    d = dl.LearnedDetour(DetourConfig(), geometry, q=q)
    d.decide(mem, np.zeros(2), False, 0, 0, 0, 7)
    s = d.chose[0]
    q[s, bad[0]], q[s, good[0]] = 5.0, 1.0
    d = dl.LearnedDetour(DetourConfig(), geometry, q=q)
    assert d.decide(mem, np.zeros(2), False, 0, 0, 0, 7) == (good[0], True)
    explore = dl.LearnedDetour(DetourConfig(), geometry, q=q, epsilon=1.0,
                               rng=np.random.default_rng(0), hold=1)
    picks = {explore.decide(mem, np.zeros(2), False, 0, 0, 0, 7)[0] for _ in range(60)}
    assert picks == set(good.tolist())  # exploring, too, only among those that do not touch
    close = np.array([[1.0, 0.2, 0.2, 0]], float)  # every forward action touches it
    d = dl.LearnedDetour(DetourConfig(), geometry, q=q)
    designed = Detour(DetourConfig(), geometry)
    assert d.decide(close, np.zeros(2), False, 0, 0, 0, 7) == designed.decide(
        close, np.zeros(2), False, 0, 0, 0, 7)
    assert d.chose is None


def test_the_parents_grade_the_blockers_offset_from_the_line_to_the_ball():
    env = envs.load("youth")
    for grade, (lo, hi) in enumerate(layouts.GRADE_OFFSETS):
        for seed in range(20):
            room = layouts.graded(env, seed, grade)
            bx, by = room.ball
            ob = room.obstacles[0]
            off = abs(-ob.x * by + ob.y * bx) / math.hypot(bx, by)  # beside the line
            assert lo - 1e-9 <= off <= hi + 1e-9
    clear = layouts.graded(env, 0, 0).obstacles[0]
    assert layouts.GRADE_OFFSETS[0][0] > ROBOT_RADIUS + 0.07 >= clear.radius  # grade 0: clear
    assert layouts.graded(env, 3, 2) == layouts.graded(env, 3, 2)
    with pytest.raises(ValueError, match="grade must be in 0..4"):
        layouts.graded(env, 0, 5)


def test_a_bad_learning_setting_is_named():
    with pytest.raises(ValueError, match="episodes"):
        dl.DetourLearningConfig(episodes=0).validate()
    with pytest.raises(ValueError, match="gamma"):
        dl.DetourLearningConfig(gamma=0).validate()
