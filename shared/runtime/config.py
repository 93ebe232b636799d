"""Service configs are dataclasses; their fields become CLI flags (help text from ``doc``)."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import types
from typing import Any, TypeVar, get_args, get_origin, get_type_hints

T = TypeVar("T")


def doc(text: str, default: Any = dataclasses.MISSING, **kw: Any) -> Any:
    """A dataclass field with help text for its CLI flag."""
    if isinstance(default, (list, dict, tuple)) and not isinstance(default, tuple):
        return dataclasses.field(default_factory=lambda: type(default)(default),
                                 metadata={"doc": text}, **kw)
    return dataclasses.field(default=default, metadata={"doc": text}, **kw)


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _base_type(tp: Any) -> Any:
    if get_origin(tp) in (types.UnionType,) or str(get_origin(tp)) == "typing.Union":
        args = [a for a in get_args(tp) if a is not type(None)]
        return args[0]
    return tp


def number(text: str) -> float:
    """An argparse type for float flags: a finite number (nan and inf are refused)."""
    value = float(text)  # argparse reports a ValueError as an invalid value
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} is not a finite number")
    return value


def add_arguments(parser: argparse.ArgumentParser, cls: type) -> None:
    """Add one flag per field of a config dataclass."""
    hints = get_type_hints(cls)
    for f in dataclasses.fields(cls):
        tp = _base_type(hints[f.name])
        help_text = f.metadata.get("doc", "")
        default = f.default if f.default is not dataclasses.MISSING else (
            f.default_factory() if f.default_factory is not dataclasses.MISSING else None)
        if tp is bool:
            parser.add_argument(_flag(f.name), dest=f.name, default=None,
                                action=argparse.BooleanOptionalAction,
                                help=f"{help_text} (default: {default})")
        elif get_origin(tp) in (tuple, list):
            inner = get_args(tp)[0] if get_args(tp) else str
            parser.add_argument(_flag(f.name), dest=f.name, default=None, nargs="+", type=inner,
                                help=f"{help_text} (default: {' '.join(map(str, default))})")
        else:
            parser.add_argument(_flag(f.name), dest=f.name, default=None,
                                type=number if tp is float else tp,
                                metavar=f.name.upper(), help=f"{help_text} (default: {default})")


def given(cls: type, args: argparse.Namespace) -> dict[str, Any]:
    """The fields of config dataclass ``cls`` that the parsed flags set (unset flags are None)."""
    hints = get_type_hints(cls)
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        v = getattr(args, f.name, None)
        if v is not None:
            tp = _base_type(hints[f.name])
            values[f.name] = tuple(v) if get_origin(tp) is tuple else v
    return values


def from_args(cls: type[T], args: argparse.Namespace, **overrides: Any) -> T:
    """Build a config from parsed flags; unset flags keep the dataclass defaults."""
    values = given(cls, args)
    values.update(overrides)
    cfg = cls(**values)
    check = getattr(cfg, "validate", None)
    if check is not None:
        check()
    return cfg


def describe(cfg: Any) -> str:
    """The resolved config as one JSON line (logged at start)."""
    return json.dumps(dataclasses.asdict(cfg), default=str, sort_keys=True)
