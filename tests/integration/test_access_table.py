"""Access control as a table, through a real router with certificates: every identity x every
stream x put / subscribe, and every identity x query of each queryable, against the rights the
stream table gives (``topics.STREAMS``, ``topics.QUERYABLES``). Anything not granted is denied."""

import os
import subprocess
import sys
import threading
import time

import pytest
import zenoh

from roboinfant.messages import topics
from roboinfant.runtime import bus, security
from tests.integration.harness import free_endpoint

CLI = [sys.executable, "-m", "roboinfant.cli"]
IDENTITIES = (*topics.SERVICES, *security.TOOL_IDENTITIES)
DATA = {s.name for s in topics.STREAMS if s.kind == "data"}


def may_put(who: str, stream: topics.Stream) -> bool:
    """The table's right to put: a stream's own publisher; the recorder its health; a replay
    the data streams."""
    if who == "replay":
        return stream.name in DATA
    return stream.publisher == who


def may_hear(who: str, stream: topics.Stream) -> bool:
    """The table's right to subscribe: a stream's subscribers; the recorder, the observer and
    the launcher everything; a replay nothing."""
    if who in ("recorder", "observer", "launcher"):
        return True
    return who in stream.subscribers


@pytest.fixture(scope="module")
def secured(tmp_path_factory):
    d = str(tmp_path_factory.mktemp("acl-certs"))
    r = subprocess.run(CLI + ["certs", d], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    ep = "tls/" + free_endpoint().split("/", 1)[1]
    router = bus.open_session(bus.BusConfig(mode="router", listen=(ep,), certs=d,
                                            identity="router"))
    # two sessions per identity: a session hears its own puts locally, past the router, so
    # what is put and what is heard are always other sessions
    sessions = {(who, k): bus.open_session(bus.BusConfig(connect=(ep,), certs=d, identity=who))
                for who in IDENTITIES for k in (0, 1)}
    try:
        yield lambda who, k=0: sessions[who, k]
    finally:
        for s in sessions.values():
            s.close()
        router.close()


class Heard:
    """What one session's subscriber heard, per key, under a lock."""

    def __init__(self) -> None:
        self.got: dict[str, list[bytes]] = {}
        self.lock = threading.Lock()

    def __call__(self, sample: zenoh.Sample) -> None:
        with self.lock:
            self.got.setdefault(str(sample.key_expr), []).append(sample.payload.to_bytes())

    def has(self, key: str, payload: bytes | None = None) -> bool:
        with self.lock:
            got = self.got.get(key, [])
            return bool(got) if payload is None else payload in got


def _until(pred, what: str, timeout: float = 15.0) -> None:
    deadline = time.monotonic() + timeout
    while not pred():
        assert time.monotonic() < deadline, what
        time.sleep(0.02)


def test_every_identity_puts_only_its_own_streams(secured):
    hear = Heard()
    sub = secured("observer", 1).declare_subscriber(f"{topics.ROOT}/{topics.DEFAULT_ROBOT}/**",
                                                    hear)
    try:
        owner = {s.name: ("recorder" if s.publisher == "recorder" else s.publisher)
                 for s in topics.STREAMS}
        # the observer hears once its declaration is through: each stream's owner puts until heard
        for s in topics.STREAMS:
            k = topics.key(s.name)
            _until(lambda k=k, s=s: secured(owner[s.name]).put(k, b"ready") or hear.has(k),
                   f"{owner[s.name]} never got {s.name} through")
        for who in IDENTITIES:
            for s in topics.STREAMS:
                secured(who).put(topics.key(s.name), f"{who}:{s.name}".encode())
            for s in topics.STREAMS:  # a session's puts keep their order: its last allowed one
                if may_put(who, s):     # heard means every earlier one had its chance
                    secured(who).put(topics.key(s.name), f"{who}:done".encode())
        for who in IDENTITIES:
            for s in topics.STREAMS:
                if may_put(who, s):
                    k = topics.key(s.name)
                    _until(lambda k=k, w=who: hear.has(k, f"{w}:done".encode()),
                           f"{who}'s put on {s.name} never arrived")
        wrong = [(who, s.name) for who in IDENTITIES for s in topics.STREAMS
                 if hear.has(topics.key(s.name), f"{who}:{s.name}".encode()) != may_put(who, s)]
        assert wrong == []
    finally:
        sub.undeclare()


def test_every_identity_hears_only_what_the_table_gives_it(secured):
    heard = {who: Heard() for who in IDENTITIES}
    subs = [secured(who).declare_subscriber(topics.key(s.name), heard[who])
            for who in IDENTITIES for s in topics.STREAMS]
    owner = {s.name: s.publisher for s in topics.STREAMS}
    try:
        def round_heard() -> bool:
            for s in topics.STREAMS:
                secured(owner[s.name], 1).put(topics.key(s.name), b"x")
            return all(heard[who].has(topics.key(s.name)) for who in IDENTITIES
                       for s in topics.STREAMS if may_hear(who, s))
        _until(round_heard, "an allowed subscriber never heard its stream")
        for _ in range(3):  # more rounds through the same router: a denied one stays silent
            round_heard()
        wrong = [(who, s.name) for who in IDENTITIES for s in topics.STREAMS
                 if heard[who].has(topics.key(s.name)) != may_hear(who, s)]
        assert wrong == []
    finally:
        for s in subs:
            s.undeclare()


def test_only_the_askers_may_ask_the_queryables(secured):
    """sim/reset: the learner alone; recorder/pause and resume: the operator's tools."""
    assert topics.ASKERS["sim/reset"] == ("learner",)
    for q, owner in topics.QUERYABLES.items():
        asker = topics.ASKERS[q][0]
        k = topics.key(q)
        able = secured(owner, 1).declare_queryable(k, lambda query: query.reply(query.key_expr,
                                                                                b"ok"))
        try:
            _until(lambda k=k, a=asker: any(r.ok is not None for r in secured(a).get(
                k, timeout=1.0)), f"{asker} never got an answer from {q}")
            for who in IDENTITIES:
                answers = [r for r in secured(who).get(k, timeout=1.0) if r.ok is not None]
                assert bool(answers) == (who in topics.ASKERS[q]), f"{who} asking {q}"
        finally:
            able.undeclare()


def test_the_table_has_every_stream_and_identity():
    assert len(IDENTITIES) == 9 and os.path.basename(__file__).startswith("test_")
    assert all(any(may_put(who, s) for who in IDENTITIES) for s in topics.STREAMS)
