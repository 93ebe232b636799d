"""Replay: republish a recording's wire bytes on the bus with the recorded timing scaled."""

from __future__ import annotations

import os
import socket
import threading
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import zenoh

from roboinfant.messages import topics
from roboinfant.recording import record
from roboinfant.recording.steer import Steering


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
    step_stream: str = ""  # a step while paused: up to the next message of this stream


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


def replay(session: zenoh.Session, plan: ReplayPlan, stop: threading.Event,
           steer: Steering | None = None, pool: Any = None) -> tuple[int, str | None, float]:
    """Publish the plan's messages once, as ``steer`` says (paused, a step, a seek, the
    rate: a terminal's keys or the bus's replay/* queries), large ones from ``pool``'s shared
    memory (``shm.SharedPool``; None: the network way); (messages sent, problem reading the
    file or None, the seconds of the timeline it followed: the recorded time, less the pauses
    with ``skip_gaps``)."""
    skip = left_out(plan.replace, plan.robot)
    rec = record.Recording(plan.path)
    gaps = record.gaps(plan.path, plan.robot) if plan.skip_gaps else []
    steer = steer or Steering(plan.rate)
    step_key = record.stream_key(plan.step_stream, plan.robot) if plan.step_stream else None
    pubs: dict[str, zenoh.Publisher] = {}
    sent, span, start_from = 0, 0.0, plan.start
    try:
        while True:  # one pass; again from the start of the file for a seek backwards
            back: float | None = None
            t_first: int | None = None
            before = 0
            anchor: tuple[float, float, int] | None = None  # (wall, timeline, steer's change)
            for ch, m in record.messages(plan.path, plan.streams, rec):
                if stop.is_set():
                    break
                if ch.topic in skip:
                    continue
                if t_first is None:
                    t_first = m.log_time
                    before = skipped(t_first, gaps)  # a pause before the first message
                rel = (m.log_time - t_first - (skipped(m.log_time, gaps) - before)) / 1e9
                if rel < start_from:
                    continue
                if plan.end is not None and rel > plan.end:
                    break
                what, anchor = _gate(steer, plan, rel, anchor, stop)
                if what == "stop":
                    break
                if what == "seek":
                    target = steer.take_seek()
                    if target is not None and target < rel:
                        back = target
                        break
                    start_from = rel if target is None else target
                    if rel < start_from:
                        continue
                if what == "step" and (step_key is None or ch.topic == step_key):
                    steer.take_step()  # this message ends the step
                pub = pubs.get(ch.topic)
                if pub is None:
                    pub = pubs[ch.topic] = session.declare_publisher(
                        ch.topic, congestion_control=zenoh.CongestionControl.BLOCK)
                pub.put(m.data if pool is None else pool.payload(m.data),
                        source_info=zenoh.SourceInfo(pub.id, sent & 0xFFFFFFFF))
                sent += 1
                span = rel - plan.start
                steer.at(rel)
            if back is None or stop.is_set():
                break
            start_from = back
    finally:
        for p in pubs.values():
            p.undeclare()
    return sent, rec.problem, span


def _gate(steer: Steering, plan: ReplayPlan, rel: float,
          anchor: tuple[float, float, int] | None, stop: threading.Event
          ) -> tuple[str, tuple[float, float, int] | None]:
    """When the message at ``rel`` of the timeline goes: ("send" when due, "step" as a step
    while paused, "seek" when a seek was asked, "stop"), and the clock's anchor (recorded time
    runs from it at the rate; each change of the steering sets it again, so a resume or a
    new rate goes on from here, without a burst)."""
    while not stop.is_set():
        if steer.seek_to is not None:
            return "seek", None
        if steer.paused:
            if steer.steps > 0:
                return "step", None
            steer.wait(0.2, stop)
            continue
        if plan.fast:
            return "send", anchor
        if anchor is None or anchor[2] != steer.changed:
            anchor = (time.monotonic(), rel, steer.changed)
        delay = anchor[0] + (rel - anchor[1]) / steer.rate - time.monotonic()
        if delay <= 0:
            return "send", anchor
        steer.wait(delay, stop)
    return "stop", anchor
