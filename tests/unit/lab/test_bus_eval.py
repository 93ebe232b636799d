"""A bus episode counted as the one-process runs count it: a contact within the step limit is a
success and ends it; collisions count up to that end, not after it."""

from roboinfant.lab.bus_eval import Episode


def test_an_episode_on_the_bus_counts_as_one_in_process():
    hit = Episode(start_frame=100, contact_frame=160, collision_frames=[170])
    assert hit.outcome(max_steps=200) == (True, False, 60)  # the collision came after the end
    late = Episode(start_frame=100, contact_frame=350, collision_frames=[120])
    assert late.outcome(max_steps=200) == (False, True, 200)  # past the limit: a timeout
    none = Episode(start_frame=0, collision_frames=[0, 5])
    assert none.outcome(max_steps=50) == (False, True, 50)  # frame 0 is the start, not a hit
    assert Episode(start_frame=0, collision_frames=[0]).outcome(50) == (False, False, 50)
