"""Youth's jobs: the numbers a user counts, for the robot and each yardstick (nan where one
did not run), as the YOUTH line prints them."""

import math

import numpy as np

from roboinfant.cli.youth import numbers_line
from roboinfant.lab.youth_runs import YouthEval, counted
from roboinfant.learner.youth import Outcome


def outcome(contact, collided, steps) -> Outcome:
    return Outcome(np.array(contact, bool), np.array(collided, bool), np.array(steps),
                   float("nan"), [[] for _ in contact])


def test_a_success_is_a_contact_without_a_collision_and_missing_yardsticks_say_nan():
    youth = outcome([1, 1, 0, 1], [0, 1, 0, 0], [100, 90, 400, 140])
    paper = outcome([1, 0, 0, 0], [1, 1, 0, 0], [50, 60, 400, 400])
    ev = YouthEval("geometric", "youth", [0, 1, 2, 3], {"youth": youth, "paper": paper}, [], 1.0)
    n = ev.numbers()
    assert (n["success"], n["contacts"], n["collisions"]) == (0.5, 0.75, 0.25)
    assert n["median_frames"] == 120  # of the successes only
    assert (n["paper_success"], n["paper_collisions"]) == (0.0, 0.5)
    assert all(math.isnan(n[k]) for k in ("pursuit_only_success", "learned_success",
                                          "random_success", "random_excursion_m"))
    assert numbers_line(counted(youth)) == ("success=0.500 contacts=0.750 collisions=0.250 "
                                            "median_frames=120")
    none = outcome([0, 0], [1, 0], [400, 400])
    assert numbers_line(counted(none)).endswith("median_frames=nan")


def test_each_failure_is_put_in_its_class():
    """A success has none; a collision is that; a timeout whose last decisions were mostly the
    detour's is a detour that never ends; one that stayed within 0.3 m circled; else it
    wandered."""
    import numpy as np

    from roboinfant.lab.youth_runs import failure, failures
    from roboinfant.learner.youth import Outcome
    line = [(0.02 * k, 0.0) for k in range(60)]
    ring = [(0.1 * np.cos(k), 0.1 * np.sin(k)) for k in range(60)]
    o = Outcome(contact=np.array([True, True, False, False, False, False]),
                collided=np.array([False, True, False, False, False, False]),
                steps=np.full(6, 900), avoid_share=0.0,
                paths=[line, line, line, ring, line, line],
                active=[[False] * 60, [False] * 60, [True] * 60, [False] * 60,
                        [True] * 20 + [False] * 40, [False] * 35 + [True] * 25])
    assert [failure(o, i) for i in range(6)] == [None, "collided", "detour_never_ends",
                                                "circling", "wandering", "wandering"]
    assert failures(o) == {"collided": 1, "detour_never_ends": 1, "circling": 1,
                           "wandering": 2}
