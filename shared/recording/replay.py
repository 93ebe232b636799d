"""Replay: republish a recording's wire bytes on the bus with the recorded timing scaled."""

from __future__ import annotations

import os
import socket
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass

import zenoh

from roboinfant.messages import topics
from roboinfant.recording import record


@dataclass
class ReplayPlan:
    """Which messages to send, and how fast."""

    path: str
    streams: tuple[str, ...] | None = None  # key expressions; None: all
    replace: tuple[str, ...] = ()  # services whose published streams are left out
    rate: float = 1.0
    fast: bool = False
    start: float = 0.0  # seconds from the first message
    end: float | None = None
    robot: str = topics.DEFAULT_ROBOT
    skip_gaps: bool = False  # the recording's pauses left out of the timeline


def skipped(log_ns: int, gaps: list[record.Gap]) -> int:
    """How much of the timeline before ``log_ns`` the recording spent paused (ns): what
    ``--skip-gaps`` leaves out (a gap still open at ``log_ns``: up to it)."""
    total = 0
    for g in gaps:
        if g.paused_ns >= log_ns:
            break
        end = log_ns if g.resumed_ns is None else min(g.resumed_ns, log_ns)
        total += end - g.paused_ns
    return total


def left_out(replace: Iterable[str], robot: str) -> set[str]:
    """Key expressions published by the replaced services (they will recompute them)."""
    return {topics.key(s.name, robot) for s in topics.STREAMS if s.publisher in set(replace)}


def stand_in(session: zenoh.Session, plan: ReplayPlan) -> list:
    """Liveliness tokens for every service whose streams this replay publishes: services accept
    a stream only from its table publisher's session, and the replayer is that now."""
    where = (socket.gethostname(), os.getpid())
    services = {s.publisher for s in topics.STREAMS if s.publisher in topics.services()
                and s.publisher not in plan.replace}
    keys = [topics.liveliness_key(svc, plan.robot, where) + f"/{session.zid()}"
            for svc in sorted(services)]
    tokens = [session.liveliness().declare_token(k) for k in keys]
    # ready when the bus answers with all of them: the router has passed them on to the
    # services, ahead of the messages that follow
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        seen = {str(r.ok.key_expr) for r in session.liveliness().get(
            topics.liveliness_key("**", plan.robot), timeout=1.0) if r.ok is not None}
        if set(keys) <= seen:
            break
        time.sleep(0.05)
    return tokens


def replay(session: zenoh.Session, plan: ReplayPlan,
           stop: threading.Event) -> tuple[int, str | None, float]:
    """Publish the plan's messages once; (messages sent, problem reading the file or None,
    the seconds of the timeline it followed: the recorded time, less the pauses with
    ``skip_gaps``)."""
    skip = left_out(plan.replace, plan.robot)
    rec = record.Recording(plan.path)
    gaps = record.gaps(plan.path, plan.robot) if plan.skip_gaps else []
    pubs: dict[str, zenoh.Publisher] = {}
    sent = 0
    t_first: int | None = None
    wall0, before, span = 0.0, 0, 0.0
    try:
        for ch, m in record.messages(plan.path, plan.streams, rec):
            if stop.is_set():
                break
            if ch.topic in skip:
                continue
            if t_first is None:
                t_first, wall0 = m.log_time, time.monotonic()
                before = skipped(t_first, gaps)  # a pause before the first message: not ours
            rel = (m.log_time - t_first - (skipped(m.log_time, gaps) - before)) / 1e9
            if rel < plan.start:
                continue
            if plan.end is not None and rel > plan.end:
                break
            if not plan.fast:
                due = wall0 + (rel - plan.start) / plan.rate
                delay = due - time.monotonic()
                if delay > 0 and stop.wait(delay):
                    break
            pub = pubs.get(ch.topic)
            if pub is None:
                pub = pubs[ch.topic] = session.declare_publisher(
                    ch.topic, congestion_control=zenoh.CongestionControl.BLOCK)
            pub.put(m.data, source_info=zenoh.SourceInfo(pub.id, sent & 0xFFFFFFFF))
            sent += 1
            span = rel - plan.start
    finally:
        for p in pubs.values():
            p.undeclare()
    return sent, rec.problem, span
