"""Pursuit on the bus, frame by frame (the agent the learner node runs): nothing before its
episode begins, a decision every frames_per_action frames, the contact's reward (eq. (6)) ending
the episode as a success, and the step limit as a timeout."""

import numpy as np

from roboinfant.learner import pursuit
from roboinfant.learner.online import PursuitAgent

STOP = 12


def agent(learn: bool = False) -> PursuitAgent:
    q = np.zeros((pursuit.N_STATES, pursuit.N_ACTIONS))
    q[:, 3] = 0.5  # a greedy table: always action 3
    return PursuitAgent(pursuit.PursuitConfig(max_steps=20), q, learn=learn, epsilon=0.0)


def test_no_action_before_the_episode_and_a_decision_every_few_frames():
    a = agent()
    assert a.observe(5, True, 160.0, 40.0) == (STOP, None) and a.decided is None
    a.begin(10)
    assert a.observe(9, True, 160.0, 40.0) == (STOP, None)  # a frame from before it began
    act, end = a.observe(10, True, 160.0, 40.0)
    assert act == 3 and end is None and a.decided is not None
    fpa = a.cfg.frames_per_action
    for k in range(11, 10 + fpa):
        assert a.observe(k, True, 160.0, 40.0) == (3, None) and a.decided is None  # held


def test_the_contact_rewards_the_last_decision_and_ends_a_success():
    a = agent(learn=True)
    a.begin(0)
    a.observe(0, True, 160.0, 40.0)
    s, act = a.last
    before = a.q[s, act]
    a.contact(2)
    assert a.observe(2, True, 160.0, 40.0)[1].success
    assert a.q[s, act] > before and a.results[-1].frames == 2
    assert a.close() is None  # none running now
    a.contact(3)
    assert a.contact_frame == 2  # a contact outside an episode changes nothing


def test_the_step_limit_is_a_timeout_and_the_world_may_end_it_first():
    a = agent()
    a.begin(0)
    ends = [a.observe(k, True, 160.0, 40.0)[1] for k in range(21)]
    assert ends[-1] is not None and not ends[-1].success and ends[-1].frames == 20
    a.begin(100)
    a.observe(101, True, 160.0, 40.0)
    end = a.close()  # the parents started the next one: a timeout of the frames seen
    assert end is not None and not end.success and end.frames == 1


def test_each_decision_backs_up_the_next_decisions_value_by_eq6():
    """Online learning mid-episode (not only at the contact): when the next decision comes,
    the last one's Q(s, a) moves by eq. (6) toward gamma max_a' Q(s', a'), with reward 0; the
    contact's update is eq. (6) with reward 1 and no bootstrap."""
    q = np.random.default_rng(3).random((pursuit.N_STATES, pursuit.N_ACTIONS))
    a = PursuitAgent(pursuit.PursuitConfig(max_steps=50), q, learn=True, epsilon=0.0)
    alpha, gamma, fpa = a.cfg.alpha_min, a.cfg.gamma, a.cfg.frames_per_action
    a.begin(0)
    a.observe(0, True, 60.0, 20.0)
    s0, a0 = a.last
    held = a.q.copy()
    for k in range(1, fpa):
        a.observe(k, True, 60.0, 20.0)
    assert np.array_equal(a.q, held)  # nothing learnt while an action is held
    a.observe(fpa, True, 250.0, 70.0)  # the next decision, in another state
    s1, a1 = a.last
    assert s1 != s0
    expect = held.copy()
    expect[s0, a0] = (1 - alpha) * held[s0, a0] + alpha * (0.0 + gamma * held[s1].max())
    assert np.allclose(a.q, expect, rtol=0, atol=1e-12)
    a.contact(fpa + 1)
    a.observe(fpa + 1, True, 250.0, 70.0)
    expect[s1, a1] = (1 - alpha) * expect[s1, a1] + alpha * 1.0
    assert np.allclose(a.q, expect, rtol=0, atol=1e-12)
