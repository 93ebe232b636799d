"""The learner's settings: episode starts parsed exactly, refused clearly."""

import pytest


def test_learner_starts_parse_and_refuse_clearly():
    from roboinfant.learner.settings import LearnerConfig, format_starts, parse_starts
    starts = [(100, 0.7213, 0.29), (101, 0.5, -0.4)]
    assert parse_starts(format_starts(starts)) == starts  # floats exactly
    for text, words in (("1,0.5", "not seed,distance,bearing"), ("x,0.5,0.1", "not seed"),
                        ("1,0.5,9", "out of range"), (";", "no episodes")):
        with pytest.raises(ValueError, match=words):
            LearnerConfig(mode="pursuit", starts=text).validate()
