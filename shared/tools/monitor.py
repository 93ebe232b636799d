"""Live terminal view for `roboinfant up`: stream rates from health counters, the flow field."""

from __future__ import annotations

import math
import threading
import time
from typing import IO

import numpy as np
import zenoh

from roboinfant.messages import msgs, topics

ARROWS = "→↗↑↖←↙↓↘"


def arrow(dx: float, dy: float, valid: bool = True) -> str:
    """One character for a flow vector (image y points down)."""
    if not valid:
        return "·"
    if math.hypot(dx, dy) < 0.5:
        return "o"
    ang = math.atan2(-dy, dx)
    return ARROWS[int(round(ang / (math.pi / 4))) % 8]


def render_flow(flow: msgs.FlowField) -> list[str]:
    """The flow field as rows of arrows, with the mean vector of the valid windows."""
    rows = []
    v, ok = flow.vectors, flow.valid
    for r in range(v.shape[0]):
        rows.append(" ".join(arrow(float(v[r, c, 0]), float(v[r, c, 1]), bool(ok[r, c]))
                             for c in range(v.shape[1])))
    mean = v[ok].mean(axis=0) if ok.any() else np.zeros(2)
    rows[0] += f"   frame {flow.frame_seq}"
    rows[1] += f"   valid {int(ok.sum())}/{ok.size}"
    rows[2] += f"   mean dx={mean[0]:+.2f} dy={mean[1]:+.2f} px"
    return rows


class Monitor:
    """Subscribes to health and flow; prints a status block every ``period`` seconds."""

    def __init__(self, session: zenoh.Session, robot: str, out: IO[str], lock: threading.Lock,
                 period: float = 2.0) -> None:
        self.out, self.lock, self.period = out, lock, period
        self.health: dict[str, msgs.Health] = {}
        self.prev: dict[str, tuple[float, dict[str, int]]] = {}
        self.flow: msgs.FlowField | None = None
        self.target: msgs.TargetObservation | None = None
        self.contacts = 0
        self.stop = threading.Event()
        self._subs = [
            session.declare_subscriber(topics.key("*/health", robot), self._on_health),
            session.declare_subscriber(topics.key("tracker/flow", robot), self._on_flow),
            session.declare_subscriber(topics.key("tracker/target", robot), self._on_target),
            session.declare_subscriber(topics.key("sim/event", robot), self._on_event),
        ]
        self.thread = threading.Thread(target=self._loop, daemon=True, name="monitor")
        self.thread.start()

    def _on_health(self, sample: zenoh.Sample) -> None:
        try:
            h = msgs.decode(sample.payload.to_bytes(), msgs.Health)
        except msgs.MessageError:
            return
        self.health[h.service] = h

    def _on_flow(self, sample: zenoh.Sample) -> None:
        try:
            self.flow = msgs.decode(sample.payload.to_bytes(), msgs.FlowField)
        except msgs.MessageError:
            return

    def _on_target(self, sample: zenoh.Sample) -> None:
        try:
            self.target = msgs.decode(sample.payload.to_bytes(), msgs.TargetObservation)
        except msgs.MessageError:
            return

    def _on_event(self, sample: zenoh.Sample) -> None:
        try:
            ev = msgs.decode(sample.payload.to_bytes(), msgs.SimEvent)
        except msgs.MessageError:
            return
        self.contacts += ev.kind == "contact"

    def lines(self) -> list[str]:
        """The status block as lines."""
        now = time.monotonic()
        rates = []
        rejected = 0
        sim_t = 0.0
        for name, h in sorted(self.health.items()):
            rejected += sum(h.rejected.values())
            sim_t = max(sim_t, h.t)
            t0, c0 = self.prev.get(name, (now, {}))
            dt = max(now - t0, 1e-9)
            for stream, n in sorted(h.published.items()):
                if stream.endswith("/health") or stream not in c0:
                    continue
                rates.append(f"{stream} {(n - c0[stream]) / dt:.0f}/s")
            self.prev[name] = (now, dict(h.published))
        out = [f"── sim t={sim_t:.1f}s  " + ("  ".join(rates) or "(measuring rates)")
               + f"  rejected={rejected}"]
        if self.flow is not None:
            out += ["   " + row for row in render_flow(self.flow)]
        tg = self.target
        if tg is not None and (tg.found or tg.lost_side != "none" or self.contacts):
            what = (f"found at x={tg.x:.0f} y={tg.y:.0f}, size {tg.size:.0f} px "
                    f"({('small', 'medium', 'large')[tg.size_level]})" if tg.found
                    else f"lost to the {tg.lost_side}")
            out.append(f"   target: {what}; contacts so far: {self.contacts}")
        return out

    def _loop(self) -> None:
        while not self.stop.wait(self.period):
            block = self.lines()
            with self.lock:
                for line in block:
                    print(line, file=self.out, flush=True)

    def close(self) -> None:
        """Stop printing and undeclare the subscribers."""
        self.stop.set()
        self.thread.join(timeout=self.period + 1)
        for s in self._subs:
            s.undeclare()
