"""The node's sender check: messages wait for their sender's token, per service."""

import time

import numpy as np

from roboinfant.messages import msgs, topics
from roboinfant.runtime import bus


class Tokens:
    """A stand-in for the node's liveliness watcher: which (service, session) pairs are live."""

    def __init__(self) -> None:
        self.live: set[tuple[str, str]] = set()

    def speaks_for(self, service: str, zid: str) -> bool:
        return (service, zid) in self.live


def node_with(streams: list[str]) -> tuple[bus.Node, Tokens, list]:
    node = bus.Node("tracker", bus.BusConfig())
    node._live = Tokens()
    got: list = []
    for st in streams:
        node._handlers[st] = (topics.lookup(st).msg, lambda m, _s=st: got.append((_s, m.seq)))
    return node, node._live, got


def frame(seq: int) -> bytes:
    return msgs.encode(msgs.Frame(t=0.1 * seq, seq=seq, frame_seq=seq, episode=0,
                                  image=np.zeros((2, 2), np.uint8)), seq=seq)


def wheels(seq: int) -> bytes:
    return msgs.encode(msgs.WheelCommand(t=0.1 * seq, seq=seq, frame_seq=seq, action=12,
                                         omega_r=0.0, omega_l=0.0, reason="action"), seq=seq)


def test_one_session_standing_in_for_two_services_keeps_both_streams():
    node, tokens, got = node_with(["camera/frame", "motor/wheels"])
    z = "a" * 32
    node._park(z, "camera/frame", frame(0))
    node._park(z, "motor/wheels", wheels(0))
    tokens.live.add(("motor", z))
    node._release("motor", z)  # the replay's motor token is heard first
    assert got == [("motor/wheels", 0)]
    assert node._waits(z, "world_sim") and not node._waits(z, "motor")
    tokens.live.add(("world_sim", z))
    node._release("world_sim", z)
    assert got == [("motor/wheels", 0), ("camera/frame", 0)]
    assert not node.rejected and z not in node._parked


def test_a_token_heard_while_its_message_waited_lets_it_through_at_expiry():
    node, tokens, got = node_with(["camera/frame"])
    z = "b" * 32
    node._park(z, "camera/frame", frame(0))
    tokens.live.add(("world_sim", z))  # heard, but its release call has not run yet
    node._expire(time.monotonic() + node.PARK_SECONDS + 0.1)
    assert got == [("camera/frame", 0)] and not node.rejected


def test_a_sender_that_never_shows_a_token_is_rejected_after_the_wait():
    node, tokens, got = node_with(["camera/frame"])
    z = "c" * 32
    node._park(z, "camera/frame", frame(0))
    tokens.live.add(("motor", z))  # a token, but not of the stream's publisher
    node._release("motor", z)
    node._expire(time.monotonic() + node.PARK_SECONDS + 0.1)
    assert got == [] and node.rejected["camera/frame"] == 1


def test_close_waits_for_a_running_handler_and_later_messages_are_not_handled():
    """Closing while a handler runs: the handler finishes before anything is undeclared (its
    publishers are still there), and a message dispatched after the stop is not handled."""
    import threading

    node = bus.Node("tracker", bus.BusConfig())
    inside, release, done = threading.Event(), threading.Event(), []

    def slow(m: msgs.Message) -> None:
        inside.set()
        release.wait(5)
        done.append(("undeclared before the handler ended", closed.is_set()))

    closed = threading.Event()
    node._handlers["camera/frame"] = (msgs.Frame, slow)
    worker = threading.Thread(target=node._dispatch, args=("camera/frame", frame(0)))
    worker.start()
    assert inside.wait(5)
    closer = threading.Thread(target=lambda: (node.close(), closed.set()))
    closer.start()
    assert not closed.wait(0.2)  # close waits for the handler
    release.set()
    worker.join(5)
    closer.join(5)
    assert done == [("undeclared before the handler ended", False)] and closed.is_set()
    node._handlers["camera/frame"] = (msgs.Frame, lambda m: done.append("late"))
    node._dispatch("camera/frame", frame(1))
    assert "late" not in done and not node.rejected


def test_a_publisher_s_repeated_or_overtaken_message_is_dropped_on_a_real_bus():
    """Peers can hear one message twice, directly and through the router, or a later one
    first: what a publisher's sequence number says came already is dropped and counted."""
    import threading

    import zenoh

    from tests.integration.harness import free_endpoint
    ep = free_endpoint()
    router = bus.open_session(bus.BusConfig(mode="router", listen=(ep,)))
    try:
        with bus.Node("tracker", bus.BusConfig(connect=(ep,))) as node:
            got, last = [], threading.Event()

            def on_frame(m: msgs.Frame) -> None:
                got.append(m.frame_seq)
                if m.frame_seq == 7:
                    last.set()
            node.subscribe("camera/frame", on_frame)
            sender = bus.open_session(bus.BusConfig(connect=(ep,)))
            try:
                token = sender.liveliness().declare_token(
                    topics.liveliness_key("world_sim", node.robot, ("elsewhere", 1))
                    + f"/{sender.zid()}")
                pub = sender.declare_publisher(topics.key("camera/frame", node.robot))
                for k, sn in enumerate([0, 1, 1, 0, 2, 9, 3, 10]):
                    pub.put(frame(k), source_info=zenoh.SourceInfo(pub.id, sn))
                assert last.wait(10.0)
                token.undeclare()
            finally:
                sender.close()
            assert got == [0, 1, 4, 5, 7]
            assert node.received["camera/frame"] == 8 and node.rejected["camera/frame"] == 3
    finally:
        router.close()


def test_sequence_numbers_wrap_around():
    node, _, _ = node_with(["camera/frame"])
    who = ("d" * 32, 3)
    assert not node._repeated(who, 2**32 - 1, "camera/frame")
    assert not node._repeated(who, 0, "camera/frame")  # the next one, modulo 2**32
    assert node._repeated(who, 2**32 - 1, "camera/frame")
    assert not node._repeated(("d" * 32, 4), 2**32 - 1, "camera/frame")  # another publisher


def test_forged_messages_on_every_stream_are_rejected_counted_never_delivered():
    """On a real bus, through the node's own liveliness watcher: a session that sets the
    source info of a publisher but holds no token, and one holding another service's token,
    put a valid message on every stream of the table. Not one is delivered; each is counted
    as rejected once its wait for the right token ends."""
    import time

    import zenoh

    from tests.integration.harness import free_endpoint
    from tests.unit.shared.samples import samples
    by_type = {type(m): m for m in samples()}
    streams = [s for s in topics.STREAMS if s.msg in by_type and s.publisher in topics.SERVICES
               and s.name != "learner/health"]  # the receiving node's own health
    assert len(streams) >= 8
    ep = free_endpoint()
    router = bus.open_session(bus.BusConfig(mode="router", listen=(ep,)))
    try:
        with bus.Node("learner", bus.BusConfig(connect=(ep,))) as node:
            got: list = []
            for st in streams:
                node.subscribe(st.name, lambda m, _s=st.name: got.append(_s))
            node.announce()  # its token, and the health loop that ends a message's wait
            # one session with no token forges every stream; for each service, a session
            # holding the next service's token (never its own) forges that service's streams
            svcs = topics.SERVICES
            bare = bus.open_session(bus.BusConfig(connect=(ep,)))
            posing = {svc: bus.open_session(bus.BusConfig(connect=(ep,))) for svc in svcs}
            tokens = []
            try:
                for i, svc in enumerate(svcs):
                    other, sess = svcs[(i + 1) % len(svcs)], posing[svc]
                    tokens.append(sess.liveliness().declare_token(
                        topics.liveliness_key(other, node.robot, ("forge", i))
                        + f"/{sess.zid()}"))
                deadline = time.monotonic() + 10.0  # the node's watcher has heard every token
                while not all(node._live.speaks_for(svcs[(i + 1) % len(svcs)],
                                                    str(posing[svc].zid()))
                              for i, svc in enumerate(svcs)):
                    assert time.monotonic() < deadline, "the forgers' tokens were never heard"
                    time.sleep(0.02)
                for st in streams:
                    for sess in (bare, posing[st.publisher]):
                        pub = sess.declare_publisher(topics.key(st.name, node.robot))
                        pub.put(msgs.encode(by_type[st.msg], seq=0),
                                source_info=zenoh.SourceInfo(pub.id, 0))
                deadline = time.monotonic() + 10.0
                while (sum(node.rejected[s.name] for s in streams) < 2 * len(streams)
                       and time.monotonic() < deadline):
                    time.sleep(0.05)
            finally:
                for t in tokens:
                    t.undeclare()
                for sess in (bare, *posing.values()):
                    sess.close()
            assert got == []
            assert {s.name: node.rejected[s.name] for s in streams} == {
                s.name: 2 for s in streams}
    finally:
        router.close()



def test_messages_parked_for_a_token_keep_their_order_when_the_token_comes_in():
    """On a real bus, at the token's arrival: a message that comes while the token is being
    heard (the watcher knows it, the parked ones are not handed on yet) waits behind them."""
    import threading

    import zenoh

    from tests.integration.harness import free_endpoint
    ep = free_endpoint()
    router = bus.open_session(bus.BusConfig(mode="router", listen=(ep,)))
    try:
        with bus.Node("tracker", bus.BusConfig(connect=(ep,))) as node:
            got, done = [], threading.Event()

            def on_frame(m: msgs.Frame) -> None:
                got.append(m.frame_seq)
                if len(got) == 6:
                    done.set()
            node.subscribe("camera/frame", on_frame)
            sender = bus.open_session(bus.BusConfig(connect=(ep,)))
            try:
                pub = sender.declare_publisher(topics.key("camera/frame", node.robot))
                zid = str(sender.zid())

                def between(service: str, z: str) -> None:
                    """The token is known, its parked messages not released yet: frame 5."""
                    if service == "world_sim" and z == zid:
                        pub.put(frame(5), source_info=zenoh.SourceInfo(pub.id, 5))
                        deadline = time.monotonic() + 5.0
                        while time.monotonic() < deadline and len(got) + sum(
                                len(w) for w in node._parked._waiting.values()) < 6:
                            time.sleep(0.001)
                node._live._listeners.insert(0, between)  # before the node's own release
                for k in range(5):  # no token yet: parked
                    pub.put(frame(k), source_info=zenoh.SourceInfo(pub.id, k))
                deadline = time.monotonic() + 5.0
                while sum(len(w) for w in node._parked._waiting.values()) < 5:
                    assert time.monotonic() < deadline, "the first five were never parked"
                    time.sleep(0.005)
                assert got == []
                token = sender.liveliness().declare_token(
                    topics.liveliness_key("world_sim", node.robot, ("elsewhere", 1))
                    + f"/{zid}")
                assert done.wait(10.0), got
                token.undeclare()
            finally:
                sender.close()
            assert got == [0, 1, 2, 3, 4, 5] and not node.rejected
    finally:
        router.close()
