"""Every message on the bus: frozen dataclasses, msgpack maps with a schema version, validated.

Wire format: a msgpack map ``{"_type": NAME, "_v": VERSION, field: value, ...}``. Arrays travel as
maps ``{"dtype": "<u1", "shape": [..], "data": <raw little-endian bytes>}``. ``decode`` checks the
type name, version, every field's type, shape, range and finiteness, and raises ``MessageError``
(never anything else) when something is wrong.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import MISSING, dataclass, field, fields, is_dataclass
from typing import Any, ClassVar

import msgpack
import msgspec
import numpy as np

from roboinfant.messages import codegen, wire
from roboinfant.science.actions import N_ACTIONS

SCHEMA_VERSION = 1
MAX_INT = 2**62


class MessageError(ValueError):
    """A message could not be decoded or failed validation."""


@dataclass(frozen=True)
class Spec:
    """How one field is checked: kind, allowed range, choices, array dtype and shape."""

    kind: str  # int | float | bool | str | array | counts | strlist
    lo: float | None = None
    hi: float | None = None
    choices: tuple[str, ...] | None = None
    dtype: str | None = None
    # None entries: any length; a name: any length, the same in every field of the message
    # that names it (a flow grid's rows and columns, a list of candidates)
    shape: tuple[int | str | None, ...] | None = None
    doc: str = ""


def _f(kind: str, doc: str = "", factory: Any = None, **kw: Any) -> Any:
    meta = {"spec": Spec(kind, doc=doc, **kw)}
    return field(metadata=meta) if factory is None else field(default_factory=factory,
                                                              metadata=meta)


def _no_box() -> np.ndarray:
    return np.zeros(0, np.float32)


def _empty() -> np.ndarray:
    return np.zeros(0)


@dataclass(frozen=True)
class Message:
    """Base of every message: sim time ``t``, publisher ``seq``, causing ``frame_seq``."""

    TYPE: ClassVar[str] = "Message"
    t: float = _f("float", "sim time in seconds", lo=0.0)
    seq: int = _f("int", "per-publisher sequence number", lo=0, hi=MAX_INT)
    frame_seq: int = _f("int", "frame that caused this message, -1 if none", lo=-1, hi=MAX_INT)


@dataclass(frozen=True)
class Frame(Message):
    """One grayscale camera image (camera/frame)."""

    TYPE: ClassVar[str] = "Frame"
    episode: int = _f("int", "episode number; a change breaks the flow chain", lo=0, hi=MAX_INT)
    image: np.ndarray = _f("array", "grayscale image", dtype="|u1", shape=(None, None))
    # the frame's causes, so that no reader joins them back from other streams
    action: int = _f("int", "the action the world stepped with into this frame; -1: none (an "
                     "episode's first frame, or an older sender)", lo=-1, hi=N_ACTIONS - 1,
                     factory=lambda: -1)
    held: bool = _f("bool", "lockstep: no command came for the last frame in time; the world "
                    "held the last one", factory=lambda: False)
    pointed: bool = _f("bool", "the operator points at the target in this frame (once per "
                       "episode, its first frame)", factory=lambda: False)
    box: np.ndarray = _f("array", "pointed: the target's image box x, y, w, h (px); empty when "
                         "it is not in view or not pointed", dtype="<f4", shape=(None,),
                         factory=_no_box)
    contact: bool = _f("bool", "the robot touched the ball in the step into this frame (the "
                       "episode's first touch)", factory=lambda: False)
    collision: bool = _f("bool", "the robot hit an obstacle in the step into this frame",
                         factory=lambda: False)


@dataclass(frozen=True)
class FlowField(Message):
    """The tracker's grid of block-matching vectors (tracker/flow), pmvf samples (§3.1)."""

    TYPE: ClassVar[str] = "FlowField"
    vectors: np.ndarray = _f("array", "(rows, cols, 2) dx, dy in pixels", dtype="<f4",
                             shape=("rows", "cols", 2))
    sad: np.ndarray = _f("array", "(rows, cols) minimum SAD D[i,j]", dtype="<i4",
                         shape=("rows", "cols"))
    valid: np.ndarray = _f("array", "(rows, cols) texture and uniqueness passed", dtype="|b1",
                           shape=("rows", "cols"))
    centers: np.ndarray = _f("array", "(rows, cols, 2) block centres x, y in pixels",
                             dtype="<f4", shape=("rows", "cols", 2))


@dataclass(frozen=True)
class TargetObservation(Message):
    """What the target tracking routine sees (tracker/target), §4.2.1."""

    TYPE: ClassVar[str] = "TargetObservation"
    found: bool = _f("bool", "target found in this frame")
    lost_side: str = _f("str", "side it was lost on", choices=("none", "left", "right"))
    x: float = _f("float", "image x of the target centre, px")
    y: float = _f("float", "image y of the target centre, px")
    size: float = _f("float", "apparent size (box side), px", lo=0.0)
    size_level: int = _f("int", "0 small (far), 1 medium, 2 large (near)", lo=0, hi=2)
    score: float = _f("float", "normalised match error, 0 best", lo=0.0)
    episode: int = _f("int", "episode of the frame it was seen in; -1: not said (older "
                      "senders)", lo=-1, hi=MAX_INT, factory=lambda: -1)
    pointed: bool = _f("bool", "its frame carried the operator's pointing: the episode's "
                       "first frame", factory=lambda: False)
    contact: bool = _f("bool", "its frame's step touched the ball", factory=lambda: False)
    collision: bool = _f("bool", "its frame's step hit an obstacle", factory=lambda: False)


@dataclass(frozen=True)
class ObstacleCandidates(Message):
    """Image regions whose flow differs from the expected field (tracker/obstacles), §4.3(a)."""

    TYPE: ClassVar[str] = "ObstacleCandidates"
    boxes: np.ndarray = _f("array", "(n, 4) x, y, w, h in pixels", dtype="<f4", shape=("n", 4))
    scores: np.ndarray = _f("array", "(n,) flow difference in pixels", dtype="<f4", shape=("n",))
    episode: int = _f("int", "episode of the frame they were seen in; -1: not said (older "
                      "senders)", lo=-1, hi=MAX_INT, factory=lambda: -1)
    pointed: bool = _f("bool", "its frame carried the operator's pointing: the episode's "
                       "first frame", factory=lambda: False)
    contact: bool = _f("bool", "its frame's step touched the ball", factory=lambda: False)
    collision: bool = _f("bool", "its frame's step hit an obstacle", factory=lambda: False)
    base: np.ndarray = _f("array", "(n,) image row where each box meets the floor, px; -1: not "
                          "measured this frame", dtype="<f4", shape=(None,), factory=_no_box)
    memory: np.ndarray = _f("array", "(m, 4) remembered obstacles: floor centre x, y and radius "
                            "(camera heights, robot frame, x ahead, y left), frames since seen",
                            dtype="<f4", shape=(None, 4), factory=lambda: np.zeros((0, 4),
                                                                                   np.float32))
    motion: np.ndarray = _f("array", "(2,) the robot's motion per frame now as babyhood learned "
                            "it: forward (camera heights), turn (rad, left +)", dtype="<f4",
                            shape=(2,), factory=lambda: np.zeros(2, np.float32))
    windows: np.ndarray = _f("array", "(k, 2) centres of the windows whose flow differs from the "
                             "expected field (what the boxes group), px", dtype="<f4",
                             shape=(None, 2), factory=lambda: np.zeros((0, 2), np.float32))
    sighted: np.ndarray = _f("array", "(s, 3) this frame's floor sightings by motion parallax, "
                             "before the memory fuses them: centre x, y and radius (camera "
                             "heights, robot frame)", dtype="<f4", shape=(None, 3),
                             factory=lambda: np.zeros((0, 3), np.float32))


@dataclass(frozen=True)
class BehaviorProposal(Message):
    """A behaviour's proposal (behavior/<name>): the action it wants and its action values."""

    TYPE: ClassVar[str] = "BehaviorProposal"
    behavior: str = _f("str", "behaviour name")
    action: int = _f("int", "proposed action index 5*r + l", lo=0, hi=N_ACTIONS - 1)
    values: np.ndarray = _f("array", "(25,) action values", dtype="<f4", shape=(N_ACTIONS,))
    active: bool = _f("bool", "whether the behaviour wants control")


@dataclass(frozen=True)
class Action(Message):
    """The arbiter's chosen action (arbiter/action)."""

    TYPE: ClassVar[str] = "Action"
    action: int = _f("int", "action index 5*r + l", lo=0, hi=N_ACTIONS - 1)
    source: str = _f("str", "behaviour whose proposal won")


@dataclass(frozen=True)
class WheelCommand(Message):
    """Wheel angular velocities (motor/wheels), the inputs of eq. (1)."""

    TYPE: ClassVar[str] = "WheelCommand"
    action: int = _f("int", "action index, -1 for a watchdog stop", lo=-1, hi=N_ACTIONS - 1)
    omega_r: float = _f("float", "right wheel angular velocity, rad/s", lo=-100.0, hi=100.0)
    omega_l: float = _f("float", "left wheel angular velocity, rad/s", lo=-100.0, hi=100.0)
    reason: str = _f("str", "why it was sent", choices=("action", "watchdog"))


@dataclass(frozen=True)
class SimEvent(Message):
    """Something that happened in the world (sim/event)."""

    TYPE: ClassVar[str] = "SimEvent"
    kind: str = _f("str", "event kind",
                   choices=("episode_start", "episode_end", "contact", "collision", "reset",
                            "operator", "held"))
    episode: int = _f("int", "episode number", lo=0, hi=MAX_INT)
    detail: str = _f("str", "free text")
    box: np.ndarray = _f("array", "operator: the target's image box x, y, w, h (px); empty when "
                         "it is not in view, and for other kinds", dtype="<f4", shape=(None,),
                         factory=_no_box)


@dataclass(frozen=True)
class StateTuple(Message):
    """One decision of a learned behaviour (learner/state): the Q-learning tuple, eq. (6)."""

    TYPE: ClassVar[str] = "StateTuple"
    behavior: str = _f("str", "the behaviour in control", choices=("pursuit", "avoid"))
    state: int = _f("int", "state index (situation x 25 + previous action); -1 at the end",
                    lo=-1, hi=2299)
    situation: int = _f("int", "visual situation 0..91 (§4.2.2); -1 at the end", lo=-1, hi=91)
    prev_action: int = _f("int", "the action taken before, -1 at an episode's start", lo=-1,
                          hi=N_ACTIONS - 1)
    reward: float = _f("float", "reward on arriving here: 1 on contact, else 0", lo=0.0,
                       hi=1.0)
    action: int = _f("int", "the action chosen", lo=0, hi=N_ACTIONS - 1)


@dataclass(frozen=True)
class ResetRequest(Message):
    """A new episode, asked of world_sim (the sim/reset query); empty fields keep its own."""

    TYPE: ClassVar[str] = "ResetRequest"
    env: str = _f("str", "environment preset or file; empty: the current one", factory=str)
    seed: int = _f("int", "the episode's seed (its room); -1: world_sim's own", lo=-1,
                   hi=MAX_INT, factory=lambda: -1)
    pose: np.ndarray = _f("array", "robot x, y (m), theta (rad); empty: the environment's",
                          dtype="<f8", shape=(None,), factory=_empty)
    target: np.ndarray = _f("array", "ball x, y (m); empty: the environment's", dtype="<f8",
                            shape=(None,), factory=_empty)
    start: np.ndarray = _f("array", "distance (m), bearing (rad) of the ball from the robot at "
                           "the origin facing +x; empty: not used", dtype="<f8", shape=(None,),
                           factory=_empty)
    parents: str = _f("str", "lem: the parents choose the start for their current level (easy "
                      "first); whole: from the whole task; empty: the request's own start",
                      choices=("", "lem", "whole"), factory=str)


@dataclass(frozen=True)
class ResetReply(Message):
    """world_sim's answer to a ResetRequest."""

    TYPE: ClassVar[str] = "ResetReply"
    ok: bool = _f("bool", "the episode was started")
    episode: int = _f("int", "the new episode's number (the old one when refused)", lo=0,
                      hi=MAX_INT)
    env: str = _f("str", "its environment")
    error: str = _f("str", "why it was refused; empty when ok")
    level: int = _f("int", "the parents' start level of the new episode; -1: not theirs",
                    lo=-1, hi=MAX_INT, factory=lambda: -1)


@dataclass(frozen=True)
class SimTruth(Message):
    """Ground truth for evaluation only (sim/truth); no behaviour may read it."""

    TYPE: ClassVar[str] = "SimTruth"
    episode: int = _f("int", "episode number", lo=0, hi=MAX_INT)
    pose: np.ndarray = _f("array", "x, y (m), theta (rad)", dtype="<f8", shape=(3,))
    velocity: np.ndarray = _f("array", "true v (m/s), omega (rad/s), eq. (1)", dtype="<f8",
                              shape=(2,))
    wheels: np.ndarray = _f("array", "actual omega_r, omega_l after motor lag", dtype="<f8",
                            shape=(2,))
    env: str = _f("str", "environment name")
    target: np.ndarray = _f("array", "target x, y, radius (m); empty if none", dtype="<f8",
                            shape=(None,))
    target_box: np.ndarray = _f("array", "target image box x, y, w, h (px); empty if not seen",
                                dtype="<f4", shape=(None,))
    obstacles: np.ndarray = _f("array", "(n, 4) obstacle x, y, radius, height (m)", dtype="<f8",
                               shape=("n", 4))
    obstacle_boxes: np.ndarray = _f("array", "(n, 4) obstacle image boxes x, y, w, h (px); "
                                    "w = 0 when out of view", dtype="<f4", shape=("n", 4))
    collisions: int = _f("int", "collisions so far this episode", lo=0, hi=MAX_INT)


@dataclass(frozen=True)
class Health(Message):
    """A service's heartbeat (<service>/health) with per-stream counters."""

    TYPE: ClassVar[str] = "Health"
    service: str = _f("str", "service name")
    pid: int = _f("int", "process id", lo=0, hi=MAX_INT)
    uptime: float = _f("float", "seconds since start", lo=0.0)
    received: dict = _f("counts", "messages received per stream")
    published: dict = _f("counts", "messages published per stream")
    rejected: dict = _f("counts", "bad messages rejected per stream")
    shared: dict = _f("counts", "of received, those that came through shared memory, per "
                      "stream", factory=dict)


@dataclass(frozen=True)
class RecorderRequest(Message):
    """Asked of the recorder (recorder/pause, recorder/resume, recorder/snapshot): nothing but
    the asking."""

    TYPE: ClassVar[str] = "RecorderRequest"


@dataclass(frozen=True)
class RecorderReply(Message):
    """The recorder's answer: whether it did what was asked, and where the recording stands."""

    TYPE: ClassVar[str] = "RecorderReply"
    ok: bool = _f("bool", "done (a pause of a paused recording, a resume of a running one: "
                  "not ok, nothing changed)")
    paused: bool = _f("bool", "the recording is paused now")
    messages: int = _f("int", "messages written so far (the black box: taken into its ring)",
                       lo=0, hi=MAX_INT)
    error: str = _f("str", "why not; empty when ok")
    file: str = _f("str", "recorder/snapshot: the snapshot file written", factory=str)


@dataclass(frozen=True)
class RecorderEvent(Message):
    """A pause or a resume of the recording (recorder/event), written into the file where it
    happened: a gap is a pause and the resume after it."""

    TYPE: ClassVar[str] = "RecorderEvent"
    kind: str = _f("str", "pause or resume", choices=("pause", "resume"))
    paused_s: float = _f("float", "resume: how long the recording was paused, s", lo=0.0)
    dropped: int = _f("int", "resume: messages that came while paused (not written)", lo=0,
                      hi=MAX_INT)


@dataclass(frozen=True)
class ReplayRequest(Message):
    """Asked of a replay (replay/pause, replay/resume, replay/seek, replay/rate)."""

    TYPE: ClassVar[str] = "ReplayRequest"
    seconds: float = _f("float", "replay/seek: where to go, s of the replay's timeline",
                        lo=0.0, factory=lambda: 0.0)
    rate: float = _f("float", "replay/rate: times recorded speed", lo=0.0, hi=1000.0,
                     factory=lambda: 1.0)


@dataclass(frozen=True)
class ReplayReply(Message):
    """A replay's answer: whether it did what was asked, and where it stands."""

    TYPE: ClassVar[str] = "ReplayReply"
    ok: bool = _f("bool", "done (a pause of a paused replay, a resume of a playing one: not "
                  "ok, nothing changed)")
    paused: bool = _f("bool", "the replay is paused now")
    time: float = _f("float", "the timeline's time of the last message sent, s (a seek: where "
                     "it goes)", lo=0.0)
    rate: float = _f("float", "times recorded speed", lo=0.0)
    error: str = _f("str", "why not; empty when ok")


MESSAGE_TYPES: dict[str, type[Message]] = {
    cls.TYPE: cls
    for cls in (Frame, FlowField, TargetObservation, ObstacleCandidates, BehaviorProposal,
                Action, WheelCommand, SimEvent, SimTruth, Health, ResetRequest, ResetReply,
                StateTuple, RecorderRequest, RecorderReply, RecorderEvent, ReplayRequest,
                ReplayReply)
}


def _quick_init(cls: type[Message]) -> Callable[..., None]:
    """An ``__init__`` with the dataclass's own signature that fills the instance's
    ``__dict__`` at once: a frozen dataclass's sets each field through ``object.__setattr__``
    (a FlowField in 5.2 µs, with this one in 3.1)."""
    params, body, env = [], [], {"_UNSET": _UNSET}
    for f in fields(cls):
        if f.default_factory is not MISSING:
            env[f"_make_{f.name}"] = f.default_factory
            params.append(f"{f.name}=_UNSET")
            body.append(f"{f.name}=_make_{f.name}() if {f.name} is _UNSET else {f.name}")
        else:
            params.append(f.name)
            body.append(f"{f.name}={f.name}")
    src = (f"def __init__(self, {', '.join(params)}):\n"
           f"    self.__dict__.update({', '.join(body)})\n")
    exec(src, env)  # noqa: S102 (source made above from the type's own field names)
    init = env["__init__"]
    init.__qualname__ = f"{cls.__name__}.__init__"
    init.__doc__ = cls.__init__.__doc__
    return init


_UNSET = object()  # a field with a default left out
for _cls in MESSAGE_TYPES.values():
    _cls.__init__ = _quick_init(_cls)


def register(cls: type[Message]) -> type[Message]:
    """Add a user's message type to the codec (its own ``TYPE``, a frozen dataclass of
    ``Message`` whose every field is declared with ``field``); ValueError naming what is wrong:
    a taken type name, a field without a spec."""
    if not (isinstance(cls, type) and issubclass(cls, Message) and is_dataclass(cls)
            and cls.__dataclass_params__.frozen):  # type: ignore[attr-defined]
        raise ValueError(f"{cls!r} is not a frozen dataclass of roboinfant's Message")
    name = cls.__dict__.get("TYPE")
    if not isinstance(name, str) or not name:
        raise ValueError(f"message {cls.__name__} declares no TYPE of its own")
    if name in MESSAGE_TYPES:
        if MESSAGE_TYPES[name] is cls:
            return cls
        raise ValueError(f"message type {name!r} ({cls.__module__}.{cls.__name__}) clashes "
                         f"with {MESSAGE_TYPES[name].__module__}.{MESSAGE_TYPES[name].__name__}")
    for f in fields(cls):
        spec = f.metadata.get("spec")
        if not isinstance(spec, Spec):
            raise ValueError(f"message {name}: field {f.name!r} is not declared with field()")
        if spec.kind not in ("int", "float", "bool", "str", "array", "counts"):
            raise ValueError(f"message {name}: field {f.name!r} has kind {spec.kind!r}")
    MESSAGE_TYPES[name] = cls
    cls.__init__ = _quick_init(cls)  # type: ignore[method-assign]
    _ANY.clear()  # the decoder of any type is made again with it
    return cls


def unregister(cls: type[Message]) -> None:
    """Take a user's message type out of the codec again (``register``'s undo, for tests)."""
    if MESSAGE_TYPES.get(cls.TYPE) is cls and cls.__module__ != __name__:
        del MESSAGE_TYPES[cls.TYPE]
        _ANY.clear()


def field_spec(kind: str, doc: str = "", factory: Any = None, **kw: Any) -> Any:
    """A message field: ``kind`` int, float, bool, str, array or counts, with its ``doc`` and
    checks (``lo``/``hi``, ``choices``, an array's ``dtype`` and ``shape``); ``factory``: a
    default (for a field added to a type after its first version)."""
    return _f(kind, doc, factory, **kw)


_SPECS: dict[type, dict[str, Spec]] = {}


def specs(cls: type[Message]) -> dict[str, Spec]:
    """Field name -> Spec for a message type (computed once per type)."""
    found = _SPECS.get(cls)
    if found is None:
        found = _SPECS[cls] = {f.name: f.metadata["spec"] for f in fields(cls)}
    return found


_DTYPES: dict[str, np.dtype] = {}


def _dtype(name: str) -> np.dtype:
    dt = _DTYPES.get(name)
    if dt is None:
        dt = _DTYPES[name] = np.dtype(name)
    return dt


def encode(msg: Message, seq: int | None = None) -> bytes:
    """Serialise a message to msgpack wire bytes (``seq``, if given, replaces ``msg.seq``): a
    map of ``_type``, ``_v`` and the fields in order, each array as dtype, shape and its own
    buffer (not a copy of it: msgspec writes it as msgpack bin)."""
    found = _ENCODERS.get(type(msg))
    if found is None:
        found = _ENCODERS[type(msg)] = codegen.encoder(msg.TYPE, SCHEMA_VERSION,
                                                       _plan(type(msg)), wire.ENCODER.encode)
    return found(msg, seq)


_ENCODERS: dict[type, Callable[..., bytes]] = {}  # per type, its encoder (made on first use)


_PLANS: dict[type, tuple[tuple[str, Spec, np.dtype | None], ...]] = {}


def _plan(cls: type[Message]) -> tuple[tuple[str, Spec, np.dtype | None], ...]:
    """A type's fields for ``encode``: name, spec and (an array's) dtype."""
    found = _PLANS.get(cls)
    if found is None:
        found = _PLANS[cls] = tuple((n, sp, _dtype(sp.dtype) if sp.kind == "array" else None)
                                    for n, sp in specs(cls).items())
    return found


def _check_number(name: str, spec: Spec, value: float) -> None:
    if not math.isfinite(value):
        raise MessageError(f"field {name!r} is not finite")
    if spec.lo is not None and value < spec.lo:
        raise MessageError(f"field {name!r}={value} below {spec.lo}")
    if spec.hi is not None and value > spec.hi:
        raise MessageError(f"field {name!r}={value} above {spec.hi}")


def _all_finite(arr: np.ndarray, n: int) -> bool:
    """Whether all ``n`` values of a float array are finite (no NaN, no infinity)."""
    return np.count_nonzero(np.isfinite(arr)) == n


def _decode_array(name: str, spec: Spec, raw: Any, finite: bool = True) -> np.ndarray:
    if type(raw) is not dict or len(raw) != 3:
        raise MessageError(f"field {name!r} is not an array map")
    try:
        dtype_name, shape, data = raw["dtype"], raw["shape"], raw["data"]
    except KeyError:
        raise MessageError(f"field {name!r} is not an array map") from None
    if dtype_name != spec.dtype:
        raise MessageError(f"field {name!r} has dtype {dtype_name!r}, wants {spec.dtype!r}")
    want_shape = spec.shape or ()
    if type(shape) is not list or len(shape) != len(want_shape):
        raise MessageError(f"field {name!r} has a bad shape {shape!r}")
    n = 1
    for got, want in zip(shape, want_shape):  # noqa: B905 (lengths checked above)
        if type(got) is not int or not 0 <= got <= 1 << 24:
            raise MessageError(f"field {name!r} has a bad shape {shape!r}")
        if isinstance(want, int) and got != want:
            raise MessageError(f"field {name!r} has shape {shape}, wants {spec.shape}")
        n *= got
    dtype = _dtype(spec.dtype)
    if type(data) is not bytes or len(data) != n * dtype.itemsize:
        raise MessageError(f"field {name!r} data length does not match shape {shape}")
    arr = np.ndarray(shape, dtype, data)  # read-only, over the message's bytes
    if finite and dtype.kind == "f" and not _all_finite(arr, n):
        raise MessageError(f"field {name!r} holds non-finite values")
    return arr


def _decode_value(name: str, spec: Spec, raw: Any, finite: bool = True) -> Any:
    kind = spec.kind
    if kind == "array":
        return _decode_array(name, spec, raw, finite)
    if kind == "bool":
        if not isinstance(raw, bool):
            raise MessageError(f"field {name!r} is not a bool")
        return raw
    if kind == "int":
        if not isinstance(raw, int) or isinstance(raw, bool):
            raise MessageError(f"field {name!r} is not an int")
        _check_number(name, spec, raw)
        return raw
    if kind == "float":
        if not isinstance(raw, (int, float)) or isinstance(raw, bool):
            raise MessageError(f"field {name!r} is not a number")
        _check_number(name, spec, float(raw))
        return float(raw)
    if kind == "str":
        if not isinstance(raw, str) or len(raw) > 4096:
            raise MessageError(f"field {name!r} is not a short string")
        if spec.choices is not None and raw not in spec.choices:
            raise MessageError(f"field {name!r}={raw!r} not one of {spec.choices}")
        return raw
    if kind == "counts":
        if not isinstance(raw, dict) or not all(
                isinstance(k, str) and isinstance(v, int) and not isinstance(v, bool) and v >= 0
                for k, v in raw.items()):
            raise MessageError(f"field {name!r} is not a map of counts")
        return dict(raw)
    raise MessageError(f"field {name!r} has unknown kind {kind!r}")  # pragma: no cover


def _unpack(data: bytes) -> dict:
    """The msgpack map of wire bytes, with size limits; MessageError if it is not one."""
    try:
        raw = msgpack.unpackb(data, raw=False, strict_map_key=True, max_bin_len=1 << 26,
                              max_str_len=1 << 20, max_array_len=1 << 16, max_map_len=1 << 12)
    except Exception as exc:  # msgpack raises many types: ExtraData, ValueError, TypeError...
        raise MessageError(f"not msgpack: {type(exc).__name__}") from None
    if not isinstance(raw, dict):
        raise MessageError("message is not a map")
    return raw


class _Fast:
    """One message type's typed wire decoding (``wire``) and what to do with what it gives:
    the whole message, or (``only``) some of its fields, all of them checked."""

    def __init__(self, cls: type[Message], only: tuple[str, ...] | None = None) -> None:
        fspecs = specs(cls)
        self.struct = wire.struct(cls.TYPE, SCHEMA_VERSION, fspecs, _added(cls),
                                  tagged=only is None)
        # decode_fields' own decoder; a whole message is decoded as one of the union (_any)
        self.decoder = msgspec.msgpack.Decoder(self.struct) if only is not None else None
        self.cls = cls
        # per field: name, may it be missing, and an array's dtype (None: not an array)
        optional = _added(cls) if only is None else frozenset()  # decode_fields: all needed
        self.fields = [(n, n in optional, _dtype(fspecs[n].dtype)
                        if fspecs[n].kind == "array" else None) for n in only or fspecs]
        # its values, with and without the float check, written out for this type (and these
        # fields) by codegen
        self.values, self.values_unchecked = (
            codegen.values_reader(self.fields, msgspec.UNSET, MessageError, _all_finite, f,
                                  _dims(cls))
            for f in (True, False))


_FAST: dict[tuple[type[Message], tuple[str, ...] | None], _Fast] = {}


def _fast(cls: type[Message], only: tuple[str, ...] | None = None) -> _Fast:
    found = _FAST.get((cls, only))
    if found is None:
        found = _FAST[cls, only] = _Fast(cls, only)
    return found


def decode(data: bytes, expected: type[Message] | None = None) -> Message:
    """Parse and validate wire bytes; raise MessageError on anything wrong."""
    if type(data) is not bytes:  # arrays are views of it: never of a buffer that may change
        data = bytes(data)
    try:
        decoder, by_struct = _any()  # a union: its tag must be there
        st = decoder.decode(data)
        fast = by_struct[type(st)]
        if expected is not None and fast.cls is not expected:
            raise MessageError("another type")
        values = fast.values(st)
    except (msgspec.MsgspecError, MessageError):
        return _decode_checked(data, expected)  # it names what is wrong
    return _message(fast.cls, values)


_ANY: list = []  # (decoder of any message type, its wire struct -> _Fast), made on first use


def _any() -> tuple[msgspec.msgpack.Decoder, dict[type, _Fast]]:
    if not _ANY:
        by_struct = {f.struct: f for f in map(_fast, MESSAGE_TYPES.values())}
        _ANY.extend((wire.union_decoder(tuple(by_struct)), by_struct))
    return _ANY[0], _ANY[1]


def _decode_checked(data: bytes, expected: type[Message] | None = None) -> Message:
    """``decode`` in Python, field by field: the path that names what is wrong."""
    raw = _unpack(data)
    name = raw.get("_type")
    cls = MESSAGE_TYPES.get(name) if isinstance(name, str) else None
    if cls is None:
        raise MessageError(f"unknown message type {name!r}")
    if expected is not None and cls is not expected:
        raise MessageError(f"got {name}, wants {expected.TYPE}")
    if raw.get("_v") != SCHEMA_VERSION:
        raise MessageError(f"{name}: schema version {raw.get('_v')!r}, wants {SCHEMA_VERSION}")
    fspecs = specs(cls)
    if len(raw) != len(fspecs) + 2:
        extra = set(raw) - set(fspecs) - {"_type", "_v"}
        if extra:
            raise MessageError(f"{name}: unknown fields {sorted(map(str, extra))}")
    values = {}
    for fname, spec in fspecs.items():
        if fname not in raw:
            if fname in _added(cls):  # a field added later: older senders leave it out
                continue
            raise MessageError(f"{name}: missing field {fname!r}")
        values[fname] = _decode_value(fname, spec, raw[fname])
    _check_dims(cls, values)
    return _message(cls, values)


def _message(cls: type[Message], values: dict[str, Any]) -> Message:
    """The message of checked field values; a field added later and left out: its default."""
    if len(values) != len(specs(cls)):
        return cls(**values)
    msg = object.__new__(cls)  # what __init__ does, without its call
    msg.__dict__.update(values)
    return msg


def _added(cls: type[Message]) -> frozenset[str]:
    """Fields with a default: added to a type after its first version."""
    return frozenset(f.name for f in fields(cls) if f.default_factory is not MISSING)


_DIMS: dict[type, tuple[tuple[str, int, str], ...]] = {}


def _dims(cls: type[Message]) -> tuple[tuple[str, int, str], ...]:
    """(field, axis, name) of every named dimension of a type's arrays (``Spec.shape``)."""
    dims = _DIMS.get(cls)
    if dims is None:
        dims = _DIMS[cls] = tuple((n, axis, d) for n, sp in specs(cls).items()
                                  if sp.kind == "array" for axis, d in enumerate(sp.shape or ())
                                  if isinstance(d, str))
    return dims


def _check_dims(cls: type[Message], values: dict[str, Any]) -> None:
    """MessageError when two arrays of ``values`` disagree on a named dimension of their
    shapes (``Spec.shape``: a flow's vectors and its validity on the grid's rows); the checked
    paths' check (the typed one is written out by codegen)."""
    clash = dims_clash(cls, {n: v.shape for n, v in values.items() if isinstance(v, np.ndarray)})
    if clash is not None:
        raise MessageError(clash)


def dims_clash(cls: type[Message], shapes: dict[str, tuple[int, ...]]) -> str | None:
    """What is wrong when arrays of these shapes (field name -> shape; a field not there is
    not asked for, or left out by an older sender) disagree on a named dimension of a type
    (``Spec.shape``); None when they agree."""
    seen: dict[str, tuple[str, int]] = {}
    for name, axis, dim in _dims(cls):
        shape = shapes.get(name)
        if shape is None:
            continue
        first = seen.setdefault(dim, (name, shape[axis]))
        if first[1] != shape[axis]:
            return (f"field {name!r} has shape {shape}: its {dim} is {shape[axis]}, field "
                    f"{first[0]!r}'s {first[1]}")
    return None


def typed_fields(cls: type[Message], names: tuple[str, ...]
                 ) -> tuple[Any, list[tuple[str, np.dtype | None]], frozenset[str]]:
    """A typed decoder of only ``names`` of a type (with ``_type`` and ``_v``; the other fields
    skipped unread, as ``decode_fields``' checked path leaves them), for readers of many
    messages at once (``columns``): the decoder, the fields (name, an array's dtype or None)
    and those of them that may be missing from the wire (left UNSET)."""
    found = _SOME.get((cls, names))
    if found is None:
        fspecs, later = specs(cls), _added(cls) & frozenset(names)
        st = wire.struct(cls.TYPE, SCHEMA_VERSION, {n: fspecs[n] for n in names}, later,
                         tagged=False, others=True)
        fields = [(n, _dtype(fspecs[n].dtype) if fspecs[n].kind == "array" else None)
                  for n in names]
        found = _SOME[cls, names] = (msgspec.msgpack.Decoder(st), fields, later)
    return found


_SOME: dict[tuple[type[Message], tuple[str, ...]], tuple] = {}


def decode_fields(data: bytes, cls: type[Message], names: tuple[str, ...],
                  finite: bool = True) -> dict[str, Any]:
    """Validate and return only some fields of a message of type ``cls`` (a fast path for
    readers of many messages); MessageError as ``decode``. With ``finite`` off, float arrays
    are not checked for NaN and infinity: the caller checks them, many messages at once."""
    if type(data) is not bytes:  # arrays are views of it: never of a buffer that may change
        data = bytes(data)
    try:
        fast = _fast(cls, names)
        st = fast.decoder.decode(data)
        return fast.values(st) if finite else fast.values_unchecked(st)
    except (msgspec.MsgspecError, MessageError):
        pass  # the checks below name what is wrong (the others are checked too: stricter)
    return _decode_fields_checked(data, cls, names, finite)


def _decode_fields_checked(data: bytes, cls: type[Message], names: tuple[str, ...],
                           finite: bool = True) -> dict[str, Any]:
    """``decode_fields`` in Python, field by field: the path that names what is wrong."""
    raw = _unpack(data)
    if raw.get("_type") != cls.TYPE:
        raise MessageError(f"not a {cls.TYPE}")
    if raw.get("_v") != SCHEMA_VERSION:
        raise MessageError(f"{cls.TYPE}: schema version {raw.get('_v')!r}")
    fspecs = specs(cls)
    out = {}
    for name in names:
        if name not in raw:
            raise MessageError(f"{cls.TYPE}: missing field {name!r}")
        out[name] = _decode_value(name, fspecs[name], raw[name], finite)
    _check_dims(cls, out)
    return out


def peek_type(data: bytes) -> str | None:
    """The ``_type`` of wire bytes without full validation, or None."""
    try:
        raw = msgpack.unpackb(data, raw=False)
    except Exception:
        return None
    return raw.get("_type") if isinstance(raw, dict) else None


def json_schema(cls: type[Message]) -> dict[str, Any]:
    """JSON Schema of a message type (used for MCAP channels and docs)."""
    props: dict[str, Any] = {"_type": {"const": cls.TYPE}, "_v": {"const": SCHEMA_VERSION}}
    for name, spec in specs(cls).items():
        if spec.kind == "array":
            prop: dict[str, Any] = {
                "type": "object",
                "description": f"{spec.doc}; raw little-endian bytes",
                "properties": {"dtype": {"const": spec.dtype},
                               "shape": {"type": "array", "items": {"type": "integer"},
                                         "minItems": len(spec.shape or ()),
                                         "maxItems": len(spec.shape or ())},
                               "data": {"type": "string", "contentEncoding": "binary"}},
                "required": ["dtype", "shape", "data"],
            }
        elif spec.kind == "counts":
            prop = {"type": "object", "additionalProperties": {"type": "integer", "minimum": 0},
                    "description": spec.doc}
        else:
            prop = {"type": {"int": "integer", "float": "number", "bool": "boolean",
                             "str": "string"}[spec.kind], "description": spec.doc}
            if spec.lo is not None:
                prop["minimum"] = spec.lo
            if spec.hi is not None:
                prop["maximum"] = spec.hi
            if spec.choices is not None:
                prop["enum"] = list(spec.choices)
        props[name] = prop
    return {"$schema": "https://json-schema.org/draft/2020-12/schema", "title": cls.TYPE,
            "description": (cls.__doc__ or "").strip(), "type": "object",
            "properties": props, "required": list(props), "additionalProperties": False}


def summarize(msg: Message, full: bool = False, small: int = 16) -> dict[str, Any]:
    """A printable dict of a message: arrays of at most ``small`` values (or all, ``full``) in
    full, larger ones summarised by shape and range."""
    out: dict[str, Any] = {"type": msg.TYPE}
    for name, spec in specs(type(msg)).items():
        value = getattr(msg, name)
        if spec.kind == "array":
            arr = np.asarray(value)
            if full or arr.size <= small:
                out[name] = arr.tolist()
            elif arr.size and arr.dtype.kind in "fiu":
                out[name] = (f"{arr.dtype}{list(arr.shape)} min={arr.min():.3g} "
                             f"max={arr.max():.3g} mean={arr.mean():.3g}")
            elif arr.size and arr.dtype.kind == "b":
                out[name] = f"bool{list(arr.shape)} true={int(arr.sum())}"
            else:
                out[name] = f"{arr.dtype}{list(arr.shape)}"
        else:
            out[name] = value
    return out


def from_json(cls: type[Message], text: str) -> Message:
    """A message of type ``cls`` from a JSON object of its fields (t, seq and frame_seq default to
    0, 0, -1; arrays as nested lists); MessageError naming what is wrong, checked as ``decode``
    checks the wire."""
    import json
    try:
        given = json.loads(text)
    except ValueError as exc:
        raise MessageError(f"not JSON: {exc}") from None
    if not isinstance(given, dict):
        raise MessageError("wants a JSON object of fields")
    fspecs = specs(cls)
    unknown = set(given) - set(fspecs)
    if unknown:
        raise MessageError(f"{cls.TYPE}: unknown fields {sorted(unknown)}; its fields: "
                           f"{', '.join(fspecs)}")
    raw: dict[str, Any] = {"_type": cls.TYPE, "_v": SCHEMA_VERSION}
    base = {"t": 0.0, "seq": 0, "frame_seq": -1}
    for name, spec in fspecs.items():
        if name in given:
            v = given[name]
        elif name in base:
            v = base[name]
        elif name in _added(cls):
            continue
        elif spec.kind == "array":
            v = []
        else:
            raise MessageError(f"{cls.TYPE}: missing field {name!r}")
        if spec.kind == "array":
            try:
                arr = np.asarray(v, dtype=np.dtype(spec.dtype))
            except (TypeError, ValueError) as exc:
                raise MessageError(f"field {name!r}: {exc}") from None
            if spec.shape and len(spec.shape) > 1 and arr.size == 0:
                arr = arr.reshape((0,) + tuple(d if isinstance(d, int) else 0
                                               for d in spec.shape[1:]))
            raw[name] = {"dtype": arr.dtype.str, "shape": list(arr.shape), "data": arr.tobytes()}
        else:
            raw[name] = v
    return decode(msgpack.packb(raw, use_bin_type=True), cls)
