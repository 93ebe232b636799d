"""The learner's episodes without a bus: an evaluation's list asked for one by one (world_sim's
own first episode and the one after the last are not counted), the free run's requests, and a
restart within an episode asking once for the next."""

from roboinfant.learner.plan import ASK_FIRST, ASK_MIDWAY, BEGIN, Plan


def test_an_evaluation_asks_for_its_episodes_one_by_one_and_then_idles():
    plan = Plan("youth", [7, 9], lambda room: f"room {room}", lambda: "free")
    assert plan.on_frame(0, pointed=True, running=False) == ASK_FIRST  # world_sim's own
    assert plan.next() == "room 7" and plan.current == 7
    assert plan.on_frame(1, pointed=True, running=False) == BEGIN
    assert plan.on_frame(1, pointed=False, running=True) is None
    assert plan.next() == "room 9"
    assert plan.on_frame(2, pointed=True, running=False) == BEGIN
    end = plan.next()  # the last one's end: then no episode is ours
    assert end.env == "youth" and end.seed == -1 and not plan.ours
    assert plan.on_frame(3, pointed=True, running=False) is None


def test_without_a_list_every_episode_is_ours_and_free_says_what_comes_next():
    plan = Plan("target", None, lambda item: "never", lambda: None)
    assert plan.ours and plan.on_frame(0, pointed=True, running=False) == BEGIN
    assert plan.next() is None  # the world starts the next on its own


def test_a_restart_within_an_episode_asks_once_for_the_next():
    plan = Plan("youth", None, lambda item: "never", lambda: "next")
    assert plan.on_frame(4, pointed=False, running=False) == ASK_MIDWAY
    assert plan.on_frame(4, pointed=False, running=False) is None  # asked once
    late = Plan("target", None, lambda item: "never", lambda: None, ask_midway=False)
    assert late.on_frame(4, pointed=False, running=False) is None  # the parents' own episodes
    heard = Plan("youth", None, lambda item: "never", lambda: "next")
    heard.on_frame(5, pointed=True, running=False)
    assert heard.on_frame(5, pointed=False, running=False) is None  # its pointing came
