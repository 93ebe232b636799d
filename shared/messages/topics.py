"""The table of streams: key expression, message type, publisher, subscribers, delivery kind.

``data`` streams are recorded and learned from: every message matters, so publishers block rather
than drop under congestion. ``control`` streams only need the latest value: publishers drop.
"""

from __future__ import annotations

from dataclasses import dataclass

from roboinfant.messages import msgs

ROOT = "infant"
DEFAULT_ROBOT = "r0"
SERVICES = ("world_sim", "tracker", "learner", "arbiter", "motor")
TOOLS = ("recorder",)  # processes that join the bus but are not part of the robot
# processes that take a service's place on the bus (its identity, token and streams)
STAND_INS = {"camera": "world_sim"}


@dataclass(frozen=True)
class Stream:
    """One row of the stream table."""

    name: str
    msg: type[msgs.Message]
    publisher: str
    subscribers: tuple[str, ...]
    kind: str  # "data" or "control"
    doc: str


STREAMS: tuple[Stream, ...] = (
    Stream("camera/frame", msgs.Frame, "world_sim", ("tracker",), "data",
           "grayscale camera image, one per sim step, with its causes: the action stepped "
           "into it, the operator's pointing, contact and collision"),
    Stream("tracker/flow", msgs.FlowField, "tracker", ("learner",), "data",
           "7x7 block-matching flow field of the floor (pmvf sample)"),
    Stream("tracker/target", msgs.TargetObservation, "tracker", ("learner",), "data",
           "the target routine's view: found or lost (side), position, size"),
    Stream("tracker/obstacles", msgs.ObstacleCandidates, "tracker", ("learner",), "data",
           "obstacle candidates: regions whose flow differs from the expected field (§4.3(a))"),
    Stream("behavior/babble", msgs.BehaviorProposal, "learner", ("arbiter",), "data",
           "random wandering proposal (babyhood)"),
    Stream("behavior/pursuit", msgs.BehaviorProposal, "learner", ("arbiter",), "data",
           "target pursuit proposal (childhood): greedy action and Q values"),
    Stream("behavior/avoid", msgs.BehaviorProposal, "learner", ("arbiter",), "data",
           "obstacle avoidance proposal (youth): active when the obstacle is very large"),
    Stream("learner/state", msgs.StateTuple, "learner", (), "data",
           "each decision's state tuple: state, situation, previous action, reward, action"),
    Stream("arbiter/action", msgs.Action, "arbiter", ("motor",), "data",
           "the action chosen by subsumption"),
    Stream("motor/wheels", msgs.WheelCommand, "motor", ("world_sim",), "data",
           "wheel angular velocities, eq. (1) inputs"),
    Stream("sim/event", msgs.SimEvent, "world_sim", (), "data",
           "the world's log: episode start/end, contact, collision, reset, held; operator's "
           "target box (no service reads it: a frame carries its own events)"),
    Stream("sim/truth", msgs.SimTruth, "world_sim", (), "data",
           "ground truth for evaluation only; no behaviour reads it"),
    Stream("recorder/event", msgs.RecorderEvent, "recorder", (), "control",
           "the recording paused or resumed (recorder/pause, recorder/resume), in the file "
           "where it happened"),
) + tuple(
    Stream(f"{svc}/health", msgs.Health, svc, (), "control", "1 Hz heartbeat with counters")
    for svc in SERVICES + TOOLS
)

QUERYABLES: dict[str, str] = {  # queryable: the one that answers it
    "sim/reset": "world_sim",
    "recorder/pause": "recorder",
    "recorder/resume": "recorder",
    "recorder/snapshot": "recorder",
    "replay/pause": "replay",
    "replay/resume": "replay",
    "replay/seek": "replay",
    "replay/rate": "replay",
}
# queryable: who may ask it on a secured bus (the learner runs the episodes; the operator's
# tools pause and resume a recording)
ASKERS: dict[str, tuple[str, ...]] = {
    "sim/reset": ("learner",),
    "recorder/pause": ("observer", "launcher"),
    "recorder/resume": ("observer", "launcher"),
    "recorder/snapshot": ("observer", "launcher"),
    "replay/pause": ("observer", "launcher"),
    "replay/resume": ("observer", "launcher"),
    "replay/seek": ("observer", "launcher"),
    "replay/rate": ("observer", "launcher"),
}

BY_NAME: dict[str, Stream] = {s.name: s for s in STREAMS}
# services a graph adds from a user's module (user_services.add): name -> the streams it reads
ADDED: dict[str, tuple[str, ...]] = {}


def services() -> tuple[str, ...]:
    """The robot's five services, then those a graph added from users' modules."""
    return SERVICES + tuple(ADDED)


def declare(service: str, streams: tuple[Stream, ...], reads: tuple[str, ...]) -> None:
    """Add a user's service to the tables: the streams it publishes (and its health stream)
    and the streams it reads; ValueError naming a clash (a service or stream name taken)."""
    if service in SERVICES or service in STAND_INS or service in TOOLS or service in ADDED:
        raise ValueError(f"service name {service!r} is taken")
    if not service.isidentifier():
        raise ValueError(f"service name {service!r} is not a name (letters, digits, _)")
    health = Stream(f"{service}/health", msgs.Health, service, (), "control",
                    "1 Hz heartbeat with counters")
    for s in (*streams, health):
        if s.name in BY_NAME:
            raise ValueError(f"stream {s.name!r} of {service} clashes with "
                             f"{BY_NAME[s.name].publisher}'s")
        if s.publisher != service:
            raise ValueError(f"stream {s.name!r}: declared by {service}, published by "
                             f"{s.publisher!r}")
    global STREAMS
    STREAMS = STREAMS + (*streams, health)
    BY_NAME.update({s.name: s for s in (*streams, health)})
    ADDED[service] = tuple(reads)


def readers(stream: str) -> tuple[str, ...]:
    """Every service that reads ``stream``: its row's subscribers and added services'."""
    row = BY_NAME.get(stream)
    own = row.subscribers if row is not None else ()
    return own + tuple(svc for svc, reads in ADDED.items() if stream in reads and svc not in own)


def key(stream: str, robot: str = DEFAULT_ROBOT) -> str:
    """The key expression of a stream: ``infant/<robot>/<stream>``."""
    return f"{ROOT}/{robot}/{stream}"


def liveliness_key(service: str, robot: str = DEFAULT_ROBOT,
                   where: tuple[str, int] | None = None) -> str:
    """The liveliness key of a service; with ``where`` = (host, pid), its token's key
    ``infant/<robot>/alive/<service>/<host>/<pid>`` (the token says where it runs)."""
    key = f"{ROOT}/{robot}/alive/{service}"
    return key if where is None else f"{key}/{where[0]}/{where[1]}"


def stop_key(service: str, robot: str, where: tuple[str, int]) -> str:
    """The queryable that asks one running instance of a service to stop (``--replace``)."""
    return f"{ROOT}/{robot}/control/stop/{service}/{where[0]}/{where[1]}"


def stream_of(key_expr: str, robot: str = DEFAULT_ROBOT) -> str | None:
    """The stream name of a concrete key expression, or None if it is not this robot's."""
    prefix = f"{ROOT}/{robot}/"
    return key_expr[len(prefix):] if key_expr.startswith(prefix) else None


def lookup(stream: str) -> Stream:
    """The table row of a stream; KeyError with the known names if absent."""
    try:
        return BY_NAME[stream]
    except KeyError:
        raise KeyError(f"unknown stream {stream!r}; known: {', '.join(BY_NAME)}") from None
