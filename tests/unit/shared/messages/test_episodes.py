"""The one reading of the frames' episode fields: a new number begins an episode (a restarted
world's 0 too), a pointing is heard for its own episode only, and a reader started within an
episode knows it never heard that episode's pointing."""

from roboinfant.messages.episodes import EpisodeWatch


def test_episodes_begin_on_a_new_number_and_the_pointing_belongs_to_its_episode():
    w = EpisodeWatch()
    assert not w.pointed and not w.midway  # nothing seen yet
    assert w.see(0, True) and w.pointed and not w.midway
    assert not w.see(0, False) and w.pointed  # the rest of episode 0
    assert w.see(1, False) and not w.pointed and w.midway  # its pointing has not come
    assert not w.see(1, True) and w.pointed and not w.midway  # late, but in its episode
    assert w.see(0, True) and w.pointed  # a restarted world counts from 0 again


def test_a_reader_started_within_an_episode_never_hears_its_pointing():
    w = EpisodeWatch()
    assert w.see(3, False) and w.midway and not w.pointed
    assert not w.see(3, False) and w.midway
    assert w.see(4, True) and w.pointed and not w.midway
