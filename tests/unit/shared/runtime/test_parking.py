"""The node's parts, pure: messages waiting for their sender's token, and one copy of each."""

from roboinfant.runtime.dedupe import SequenceCheck
from roboinfant.runtime.parking import MAX_SESSIONS, MAX_WAITING, Parking


def _parking():
    on, refused = [], []
    return Parking(lambda st, d: on.append((st, d)), lambda st, by, z: refused.append((st, z)),
                   wait=1.0), on, refused


def test_what_waits_keeps_its_order_and_goes_on_with_its_own_token():
    p, on, refused = _parking()
    live = {("world_sim", "z")}
    speaks = lambda svc, z: (svc, z) in live  # noqa: E731
    p.park("z", "camera/frame", b"0", 0.0, speaks)
    p.park("z", "motor/wheels", b"w", 0.1, speaks)
    p.park("z", "camera/frame", b"1", 0.2, speaks)
    assert p.waits("z", "world_sim") and p.waits("z", "motor") and not p.waits("y", "motor")
    p.release("world_sim", "z")
    assert on == [("camera/frame", b"0"), ("camera/frame", b"1")] and "z" in p
    p.expire(5.0, speaks)  # motor's token never came
    assert refused == [("motor/wheels", "z")] and not p


def test_too_many_senders_or_messages_are_refused_not_kept():
    p, on, refused = _parking()
    never = lambda svc, z: False  # noqa: E731
    for k in range(MAX_SESSIONS + 2):
        p.park(f"s{k}", "camera/frame", b"x", 0.0, never)
    assert len(refused) == 2
    for _ in range(MAX_WAITING + 1):
        p.park("s0", "camera/frame", b"y", 0.0, never)
    assert len(refused) == 4  # the oldest of s0's went (it had one already)


def test_a_publishers_sequence_only_goes_forward_modulo_two_to_the_32():
    check = SequenceCheck()
    pub = ("zid", 3)
    assert check.repeated(pub, 5) is None
    assert check.repeated(pub, 5) == 5  # the same one again
    assert check.repeated(pub, 4) == 5  # overtaken
    assert check.repeated(pub, 6) is None
    assert check.repeated(("zid", 4), 0) is None  # another publisher counts apart
    assert check.repeated(pub, 2**32 - 1) == 6  # far behind is not ahead
    wrap = SequenceCheck()
    assert wrap.repeated(pub, 2**32 - 1) is None and wrap.repeated(pub, 0) is None  # wraps
