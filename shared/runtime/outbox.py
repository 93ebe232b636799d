"""What a step hands its runner: the messages it wants published, in order, the questions it
wants asked (a reset request of sim/reset), and what it wants said in the log. A step fills
one; the runner (a service's node) empties it. No I/O here."""

from __future__ import annotations

from dataclasses import dataclass, field

from roboinfant.messages import msgs


@dataclass(frozen=True)
class Note:
    """A line for the log: ``level`` info or warning; ``kind`` set: a complaint about input,
    rate-limited by kind as the node's bad-input log is."""

    level: str
    text: str
    kind: str = ""


@dataclass
class Outbox:
    """Messages to publish, (stream, message) in order, questions to ask, (queryable,
    message), and notes for the log."""

    messages: list[tuple[str, msgs.Message]] = field(default_factory=list)
    notes: list[Note] = field(default_factory=list)
    asks: list[tuple[str, msgs.Message]] = field(default_factory=list)

    def put(self, stream: str, msg: msgs.Message) -> None:
        """Publish ``msg`` on ``stream`` (when the runner empties the box)."""
        self.messages.append((stream, msg))

    def say(self, level: str, text: str, kind: str = "") -> None:
        """Log ``text`` at ``level`` (a ``kind``: a rate-limited complaint)."""
        self.notes.append(Note(level, text, kind))

    def ask(self, name: str, msg: msgs.Message) -> None:
        """Ask queryable ``name`` with ``msg`` (the runner says how and when)."""
        self.asks.append((name, msg))

    def take(self) -> Outbox:
        """Everything in the box, in a box of its own; this one is left empty."""
        out = Outbox(self.messages, self.notes, self.asks)
        self.messages, self.notes, self.asks = [], [], []
        return out
