"""One copy of each message: per publisher, only newer sequence numbers pass (modulo 2**32)."""

from roboinfant.runtime.dedupe import SequenceCheck


def test_a_second_copy_or_an_overtaken_message_is_named_by_the_last_number():
    check = SequenceCheck()
    a, b = ("zid-a", 1), ("zid-b", 1)
    assert check.repeated(a, 5) is None
    assert check.repeated(a, 5) == 5  # heard twice
    assert check.repeated(a, 3) == 5  # overtaken on another path
    assert check.repeated(b, 3) is None  # another publisher counts on its own
    assert check.repeated(a, 6) is None
    assert check.repeated(a, 2**32 - 1) == 6  # half the circle behind: old, not new
    wrap = SequenceCheck()
    assert wrap.repeated(a, 2**32 - 1) is None and wrap.repeated(a, 0) is None  # wraps
