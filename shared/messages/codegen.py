"""Per message type, the Python source of ``msgs``' encoder and of its typed decoding's last step,
written out field by field (no loop over specs, no per-field calls) and compiled once.

What each generated function does is what ``msgs.encode`` and the checked path of decoding
(``msgs._decode_checked``, ``msgs._decode_fields_checked``) do for that type, with the same
conversions and checks: the same bytes out, equal arrays and the same ``MessageError`` in
(``tests/unit/shared/messages/test_wire.py`` compares them on thousands of mutated messages).
They skip the interpreter's work of walking the field table for every message
(``benchmarks/bench_codec.py`` times them), and, decoding, two numpy calls where there is little
to do: an empty array is one kept per shape, and a float array of a few values is checked for
finiteness in Python. Pure: no I/O; the names the sources use come in ``env``.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Callable
from typing import Any

import numpy as np

FEW_VALUES = 32  # float arrays up to this size are checked value by value, in Python
EMPTY_SHAPES_KEPT = 8  # per array field, the empty shapes whose one array is kept

# field kind -> the expression that makes a scalar field's wire value from ``{v}``
_SCALAR = {"float": "float({v})", "int": "int({v})", "bool": "bool({v})",
           "counts": "{{str(k): int(n) for k, n in {v}.items()}}"}


def _compile(src: str, env: dict[str, Any], name: str) -> Callable[..., Any]:
    code = compile(src, f"<roboinfant.messages.codegen {name}>", "exec")
    exec(code, env)  # noqa: S102 (source made here from a message type's own field table)
    return env[name]


def encoder(tag: str, version: int, plan: tuple[tuple[str, Any, np.dtype | None], ...],
            encode_map: Callable[[dict], bytes]) -> Callable[..., bytes]:
    """``encode(msg, seq=None) -> bytes`` of one message type: its wire map (``_type``,
    ``_v``, the fields in ``plan``'s order; an array as dtype, shape and its own buffer) given
    to ``encode_map``; ``seq``, if given, replaces the message's."""
    env: dict[str, Any] = {"_enc": encode_map, "_ndarray": np.ndarray,
                           "_contig": np.ascontiguousarray}
    lines = ["def encode(msg, seq=None):", "    d = msg.__dict__"]
    items = [f'"_type": {tag!r}', f'"_v": {version!r}']
    for k, (name, spec, dtype) in enumerate(plan):
        if dtype is None:
            value = _SCALAR.get(spec.kind, "{v}").format(v=f"d[{name!r}]")
            if name == "seq":
                lines.append(f"    s = {value}")
                lines.append("    if seq is not None:")
                lines.append("        s = int(seq)")
                value = "s"
            items.append(f"{name!r}: {value}")
            continue
        env[f"_dt{k}"] = dtype
        lines += [f"    a{k} = d[{name!r}]",
                  f"    if (type(a{k}) is not _ndarray or a{k}.dtype != _dt{k} or not a{k}.ndim",
                  f"            or not a{k}.flags.c_contiguous):",
                  f"        a{k} = _contig(a{k}, dtype=_dt{k})"]
        items.append(f'{name!r}: {{"dtype": {dtype.str!r}, "shape": a{k}.shape, '
                     f'"data": a{k}.data}}')
    lines.append("    return _enc({" + ", ".join(items) + "})")
    return _compile("\n".join(lines) + "\n", env, "encode")


def values_reader(fields: list[tuple[str, bool, np.dtype | None]], unset: object,
                  error: type[Exception], all_finite: Callable[[np.ndarray, int], bool],
                  finite: bool = True, dims: tuple[tuple[str, int, str], ...] = ()
                  ) -> Callable[[Any], dict[str, Any]]:
    """``values(st) -> dict`` of a decoded wire struct: each field of ``fields`` (name, may it be
    missing, an array's dtype or None) in order; an array built over the message's bytes, its
    data's length checked against its shape and a float array's ``n`` values by
    ``all_finite(array, n)`` (``error`` otherwise); an empty array (no values) one kept per
    shape, read-only as the others, over no message; a field that may be missing and is
    (``unset``) left out; with ``finite`` off, float arrays are not checked (a reader of many
    messages checks them all at once); ``dims`` (field, axis, name): the required arrays that
    name one dimension must agree on it (``error`` without its names: the checked path names
    them). Building an array costs 1 µs in a hot loop and ten
    times that in a service that has just woken (README, speed), and empty ones are common
    (boxes of nothing seen, the tables of a world with no obstacles)."""
    env: dict[str, Any] = {"_unset": unset, "_Err": error, "_ndarray": np.ndarray,
                           "_prod": math.prod, "_finite": all_finite, "_all": all, "_map": map,
                           "_isfinite": math.isfinite}
    lines = ["def values(st):", "    r = {}"]
    shapes: dict[str, str] = {}  # a required array's name -> the local holding its shape
    for k, (name, optional, dtype) in enumerate(fields):
        pad = "    "
        lines.append(f"{pad}v = st.{name}")
        if optional:
            lines.append(f"{pad}if v is not _unset:")
            pad += "    "
        else:  # a required field is never missing from a decoded struct; as msgs checks it
            lines += [f"{pad}if v is _unset:",
                      f"{pad}    raise _Err({f'missing field {name!r}'!r})"]
        if dtype is None:
            lines.append(f"{pad}r[{name!r}] = v")
            continue
        env[f"_dt{k}"], env[f"_none{k}"] = dtype, {}
        if not optional:
            shapes[name] = f"s{k}"
            lines.append(f"{pad}s{k} = v.shape")
        lines += [f"{pad}n = _prod(v.shape)",
                  f"{pad}if len(v.data) != n * {dtype.itemsize}:",
                  f"{pad}    raise _Err({f'field {name!r} data length does not match shape '!r}"
                  " + str(v.shape))",
                  f"{pad}if n:",
                  f"{pad}    a = _ndarray(v.shape, _dt{k}, v.data)"]
        if dtype.kind == "f" and finite:
            check = "_finite(a, n)"
            if dtype.byteorder in "<=" and sys.byteorder == "little":
                # a few values: Python's own loop over them is quicker than numpy's ufuncs
                check = (f"(_all(_map(_isfinite, v.data.cast({dtype.char!r}))) "
                         f"if n <= {FEW_VALUES} else {check})")
            lines += [f"{pad}    if not {check}:",
                      f"{pad}        raise _Err({f'field {name!r} holds non-finite values'!r})"]
        lines += [f"{pad}else:",  # an empty array: one per shape, made once (it holds nothing)
                  f"{pad}    a = _none{k}.get(v.shape)",
                  f"{pad}    if a is None:",
                  f"{pad}        a = _ndarray(v.shape, _dt{k}, b'')  # not over the message",
                  f"{pad}        if len(_none{k}) < {EMPTY_SHAPES_KEPT}:",
                  f"{pad}            _none{k}[v.shape] = a",
                  f"{pad}r[{name!r}] = a"]
    first: dict[str, str] = {}  # a dimension's name -> where it is read first
    unequal = []
    for name, axis, dim in dims:
        if name in shapes:
            here = f"{shapes[name]}[{axis}]"
            if dim in first:
                unequal.append(f"{first[dim]} != {here}")
            else:
                first[dim] = here
    if unequal:
        lines += [f"    if {' or '.join(unequal)}:",
                  "        raise _Err('arrays disagree on a named dimension')"]
    lines.append("    return r")
    return _compile("\n".join(lines) + "\n", env, "values")
