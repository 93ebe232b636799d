"""The messages' wire schemas for msgspec: what ``msgs`` checks in Python, checked in C.

``msgs.decode`` first decodes a message with the typed decoder built here from the message's
field specs: the type tag, the schema version, every scalar's type and range (a float's range
also rejects NaN and infinity), a string's length and choices, a map of counts, the array maps'
keys, dtypes and fixed lengths, no unknown fields. What is left for Python is each array's
length against its shape and its floats' finiteness. Whatever the typed decoder refuses goes
through ``msgs``' own checks, which name what was wrong; so the errors are the same, and a
message the typed decoder accepts is one those checks accept too.
"""

from __future__ import annotations

import functools
import operator
from typing import Annotated, Any, Literal

import msgspec
from msgspec import Meta

MAX_BIN = 1 << 26  # as msgs' msgpack limits: 64 MiB for one array's data
MAX_STR = 4096  # a string field's length
MAX_COUNTS = 1 << 12  # keys of a map of counts
MAX_KEY = 1 << 18  # characters of a key: at most 4 bytes each, within msgs' 1 MiB strings
FLOAT_MAX = 1.7e308  # a float's default bounds: finite ones keep NaN and infinity out
MAX_DIM = 1 << 24  # one array dimension's length
_DIM = Annotated[int, Meta(ge=0, le=MAX_DIM)]

ENCODER = msgspec.msgpack.Encoder()


def array(dtype: str, shape: tuple[int | str | None, ...]) -> type[msgspec.Struct]:
    """The wire map of one array field, ``{"dtype": "<f4", "shape": [..], "data": <bytes>}``:
    its dtype, number of dimensions and fixed lengths checked; its data a view of the
    message's bytes (the length against the shape is the caller's to check)."""
    dims = tuple(Literal[n] if isinstance(n, int) else _DIM for n in shape)
    return msgspec.defstruct(
        "Array", [("dtype", Literal[dtype]), ("shape", tuple[dims] if dims else tuple[()]),
                  ("data", Annotated[memoryview, Meta(max_length=MAX_BIN)])],
        forbid_unknown_fields=True, frozen=True)


def _scalar(spec: Any) -> Any:
    """The msgspec type of one field spec (the ``msgs.Spec`` kinds)."""
    kind = spec.kind
    if kind == "array":
        return array(spec.dtype, spec.shape or ())
    if kind == "bool":
        return bool
    if kind == "int":
        bounds = {k: v for k, v in (("ge", spec.lo), ("le", spec.hi)) if v is not None}
        return Annotated[int, Meta(**bounds)] if bounds else int
    if kind == "float":
        lo = -FLOAT_MAX if spec.lo is None else spec.lo
        hi = FLOAT_MAX if spec.hi is None else spec.hi
        return Annotated[float, Meta(ge=lo, le=hi)]
    if kind == "str":
        if spec.choices is not None:
            return Literal[tuple(spec.choices)]
        return Annotated[str, Meta(max_length=MAX_STR)]
    if kind == "counts":
        key = Annotated[str, Meta(max_length=MAX_KEY)]
        return Annotated[dict[key, Annotated[int, Meta(ge=0)]], Meta(max_length=MAX_COUNTS)]
    raise ValueError(f"no wire type for field kind {kind!r}")


def struct(tag: str, version: int, specs: dict[str, Any], optional: frozenset[str],
           tagged: bool = True, others: bool = False) -> type[msgspec.Struct]:
    """The msgspec Struct of a message type: ``_type``, ``_v`` and its fields; ``optional``
    fields may be missing (UNSET). ``tagged``: the type is a tag, for decoding it as one of a
    union (a lone tagged Struct lets the tag be missing); else ``_type`` is a required field.
    ``others``: fields not in ``specs`` are skipped unread (some fields of a message), not
    refused."""
    head = [("wire_version_", Literal[version])]
    if not tagged:
        head.insert(0, ("wire_type_", Literal[tag]))
    required, later = [], []
    for name, spec in specs.items():
        typ = _scalar(spec)
        if name in optional:
            later.append((name, typ | msgspec.UnsetType, msgspec.UNSET))
        else:
            required.append((name, typ))
    tagging = {"tag_field": "_type", "tag": tag} if tagged else {}
    return msgspec.defstruct(
        f"{tag}Wire", [*head, *required, *later], **tagging,
        rename={"wire_version_": "_v", "wire_type_": "_type"},
        forbid_unknown_fields=not others, frozen=True)


def union_decoder(structs: tuple[type[msgspec.Struct], ...]) -> msgspec.msgpack.Decoder:
    """One decoder for any of ``structs``, chosen by the ``_type`` tag."""
    return msgspec.msgpack.Decoder(functools.reduce(operator.or_, structs))
