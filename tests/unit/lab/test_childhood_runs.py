"""Childhood's jobs: the bus run compared with the pixel run episode by episode, a held frame
counting as a difference."""

import dataclasses

import pytest

from roboinfant.lab.childhood_runs import PursuitEpisode, share_equal
from roboinfant.lab.youth_runs import YouthEpisode


def test_the_bus_equals_the_pixels_only_episode_for_episode():
    px = [PursuitEpisode(100 + i, 0.5, 0.1 * i, i % 2 == 0, 40 + i) for i in range(4)]
    assert share_equal(px[:2], px) == 1.0  # the bus ran the first two
    other = [px[0], dataclasses.replace(px[1], frames=px[1].frames + 1)]
    assert share_equal(other, px) == 0.5
    held = [px[0], dataclasses.replace(px[1], held=1)]  # the world stepped without a command
    assert share_equal(held, px) == 0.5
    assert share_equal([px[1], px[0]], px) == 0.0  # the right outcomes, in the wrong episodes
    room = YouthEpisode(7, True, True, False, 120, "ab12")
    assert share_equal([dataclasses.replace(room, actions="ab13")], [room]) == 0.0
    for bus, pixels in (([], px), (px, px[:2])):
        with pytest.raises(ValueError, match="no episodes to compare"):
            share_equal(bus, pixels)
