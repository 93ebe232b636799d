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
