"""Many messages of one type decoded at once into columns: a reader of a recording's streams
(`babyhood fit`) gets each field as one array or list instead of a message at a time.

A message is in a column when its named fields pass ``msgs.decode_fields``' checks (the typed
decoder's, the data's length against its shape, the named dimensions, with ``finite`` the
floats); its other fields are skipped unread, as ``decode_fields``' checked path leaves them.
The others are named by their place in ``Decoded.bad``. The checks that ``decode_fields``
makes once per message are made here once per column.
"""

from __future__ import annotations

import gc
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from operator import attrgetter
from types import SimpleNamespace
from typing import Any

import msgspec
import numpy as np

from roboinfant.messages import msgs


@dataclass
class Columns:
    """The messages whose arrays have one set of shapes: their places in the input
    (``index``), each array field stacked (messages first) and each scalar field as a list."""

    index: np.ndarray
    values: dict[str, Any]

    def __len__(self) -> int:
        return len(self.index)


@dataclass
class Decoded:
    """What ``decode_columns`` made of its input: a ``Columns`` per set of array shapes, in
    the order their first message came, and the places of the messages that did not decode."""

    groups: list[Columns] = field(default_factory=list)
    bad: list[int] = field(default_factory=list)


def decode_columns(payloads: Sequence[bytes | memoryview], cls: type[msgs.Message],
                   names: tuple[str, ...], finite: bool = True) -> Decoded:
    """The fields ``names`` of many wire messages of type ``cls``, as columns (``Decoded``);
    a payload may be a view of an immutable buffer (the columns are copies)."""
    # the decoded structs stay alive until stacked: the collector would walk them all again
    # and again (a recording's 17,000 flows decoded 7x slower)
    enabled = gc.isenabled()
    gc.disable()
    try:
        return _columns(payloads, cls, names, finite)
    finally:
        if enabled:
            gc.enable()


def _columns(payloads: Sequence[bytes | memoryview], cls: type[msgs.Message],
             names: tuple[str, ...], finite: bool) -> Decoded:
    decoder, fields, optional = msgs.typed_fields(cls, names)
    out = Decoded()
    try:  # the common case, every message sound: the loops below run in C (map, zip, count)
        structs, where = list(map(decoder.decode, payloads)), list(range(len(payloads)))
    except msgspec.MsgspecError:
        structs, where = _one_by_one(payloads, cls, names, finite, decoder, out.bad)
    # a field added later may be missing (UNSET): decode_fields wants every field it names
    for name in optional:
        got = list(map(attrgetter(name), structs))
        if msgspec.UNSET in got:
            structs, where = _keep(structs, where, [v is not msgspec.UNSET for v in got],
                                   out.bad)
    arrays = [(name, dtype) for name, dtype in fields if dtype is not None]
    held = {name: list(map(attrgetter(name), structs)) for name, _dt in arrays}
    sigs = list(zip(*(map(_SHAPE, held[name]) for name, _dt in arrays), strict=True)) \
        if arrays else [()] * len(structs)
    distinct = dict.fromkeys(sigs)  # the sets of shapes, in the order they first came
    for sig in distinct:
        members = (list(range(len(structs))) if len(distinct) == 1 else
                   [k for k, s in enumerate(sigs) if s == sig])
        shape_of = dict(zip((n for n, _dt in arrays), sig, strict=True))
        if msgs.dims_clash(cls, shape_of) is not None:
            out.bad.extend(where[k] for k in members)
            continue
        # each array's data as long as its shape says, else the message is bad
        datas = {}
        for name, dtype in arrays:
            datas[name] = list(map(_DATA, (held[name][k] for k in members)))
            want = math.prod(shape_of[name]) * dtype.itemsize
            lengths = list(map(len, datas[name]))
            if lengths.count(want) != len(lengths):
                sound = [n == want for n in lengths]
                out.bad.extend(where[k] for k, ok in zip(members, sound, strict=True) if not ok)
                members = [k for k, ok in zip(members, sound, strict=True) if ok]
                datas = {n: [d for d, ok in zip(v, sound, strict=True) if ok]
                         for n, v in datas.items()}
        if not members:
            continue
        index = np.array([where[k] for k in members], dtype=np.int64)
        values: dict[str, Any] = {}
        ok = np.ones(len(members), bool)
        for name, dtype in arrays:
            stack = np.frombuffer(b"".join(datas[name]), dtype).reshape(len(members),
                                                                        *shape_of[name])
            if finite and dtype.kind == "f":
                ok &= np.isfinite(stack.reshape(len(members), -1)).all(axis=1)
            values[name] = stack
        group = [structs[k] for k in members] if len(members) < len(structs) else structs
        for name, dtype in fields:
            if dtype is None:
                values[name] = list(map(attrgetter(name), group))
        if not ok.all():  # floats that are not finite: those messages are bad
            out.bad.extend(index[~ok].tolist())
            index = index[ok]
            values = {n: v[ok] if isinstance(v, np.ndarray) else
                      [x for x, keep in zip(v, ok.tolist(), strict=True) if keep]
                      for n, v in values.items()}
        if len(index):
            out.groups.append(Columns(index, values))
    out.bad.sort()
    return out


_SHAPE, _DATA = attrgetter("shape"), attrgetter("data")


def _one_by_one(payloads: Sequence[bytes | memoryview], cls: type[msgs.Message],
                names: tuple[str, ...], finite: bool, decoder: Any, bad: list[int]
                ) -> tuple[list, list[int]]:
    """Each payload decoded by itself, as ``decode_fields`` does (its checked path when the
    typed decoder refuses it): the structs and their places; the others' places into ``bad``."""
    structs, where = [], []
    for i, data in enumerate(payloads):
        try:
            structs.append(decoder.decode(data))
        except msgspec.MsgspecError:
            try:
                got = msgs.decode_fields(bytes(data), cls, names, finite)
            except msgs.MessageError:
                bad.append(i)
                continue
            structs.append(SimpleNamespace(**{
                n: _Array(v.shape, v.tobytes()) if isinstance(v, np.ndarray) else v
                for n, v in got.items()}))
        where.append(i)
    return structs, where


@dataclass(frozen=True)
class _Array:
    """An array the checked path decoded, as the typed decoder gives one: shape and bytes."""

    shape: tuple[int, ...]
    data: bytes


def _keep(structs: list, where: list[int], keep: list[bool], bad: list[int]
          ) -> tuple[list, list[int]]:
    """``structs`` and ``where`` at the places ``keep`` says; the others' places into ``bad``."""
    bad.extend(w for w, k in zip(where, keep, strict=True) if not k)
    return ([s for s, k in zip(structs, keep, strict=True) if k],
            [w for w, k in zip(where, keep, strict=True) if k])
