"""Reading the project's .npz files (models, policies): each failure named in plain words.

``np.load`` fails in many ways on a file that is not what it should be: a truncated archive is
``BadZipFile``, an empty file ``EOFError``, an ``.npy`` array comes back as an array, any other
bytes are "pickled data", a missing array is a ``KeyError``. Every loader says which in the same
words, and which file it was, so a user can tell a damaged file from the wrong one.
"""

from __future__ import annotations

import dataclasses
import json
import math
import zipfile
from typing import Any

import numpy as np


def read_arrays(path: str, names: tuple[str, ...], what: str, optional: tuple[str, ...] = (),
                texts: tuple[str, ...] = ()) -> dict[str, np.ndarray]:
    """The arrays ``names`` (and those of ``optional`` it holds) of the .npz file ``path``,
    each of numbers (or booleans) but those named in ``texts``; ValueError
    ``"{path}: not a {what}: …"`` saying what is wrong (no pickles are loaded)."""
    def bad(reason: str) -> ValueError:
        return ValueError(f"{path}: not a {what}: {reason}")
    try:
        z = np.load(path, allow_pickle=False)
    except IsADirectoryError:
        raise bad("it is a directory") from None
    except OSError as exc:
        raise bad(exc.strerror or str(exc)) from None
    except (ValueError, EOFError, zipfile.BadZipFile):  # other bytes, empty, cut short
        raise bad("not a NumPy .npz archive, or a damaged one") from None
    if not isinstance(z, np.lib.npyio.NpzFile):
        raise bad("a single .npy array, not an .npz archive")
    with z:
        missing = [n for n in names if n not in z.files]
        if missing:
            raise bad(f"it has no {', '.join(map(repr, missing))} "
                      f"(it holds {', '.join(map(repr, z.files)) or 'nothing'})")
        out = {}
        for n in (*names, *(o for o in optional if o in z.files)):
            try:
                out[n] = z[n]
            except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
                text = "object data" if "pickle" in str(exc) or "Object" in str(exc) else \
                    "damaged"
                raise bad(f"its {n!r} array is {text}") from None
            if n not in texts and out[n].dtype.kind not in "biuf":
                raise bad(f"its {n!r} array holds {out[n].dtype} values, not numbers")
    return out


_KINDS: dict[str, tuple[tuple[type, ...], str]] = {
    "bool": ((bool,), "true or false"), "int": ((int,), "a whole number"),
    "float": ((int, float), "a finite number"), "str": ((str,), "a string")}


def settings(cls: type, text: Any, path: str, what: str, field: str) -> Any:
    """A settings dataclass from the JSON ``text`` stored in array ``field``, each setting of
    its field's kind and the whole validated; ValueError naming the file and the field when
    it does not parse, does not fit ``cls`` or holds a setting no run could mean."""
    def bad(reason: str) -> ValueError:
        return ValueError(f"{path}: not a {what}: its {field!r} {reason}")
    try:
        values = json.loads(str(text))
    except json.JSONDecodeError as exc:
        raise bad(f"is not JSON ({exc.msg})") from None
    if not isinstance(values, dict):
        raise bad("is not a table of settings")
    kinds = {f.name: str(f.type) for f in dataclasses.fields(cls)}
    for name, value in values.items():
        want, words = _KINDS.get(kinds.get(name, ""), ((), ""))
        if want and (not isinstance(value, want) or (bool not in want and isinstance(value, bool))
                     or (isinstance(value, float) and not math.isfinite(value))):
            raise bad(f"has {name} = {value!r}, not {words}")
    try:
        out = cls(**values)
    except TypeError as exc:  # an unknown or missing setting: another version's file
        raise bad(str(exc).split("() ", 1)[-1]) from None
    if hasattr(out, "validate"):
        try:
            out.validate()
        except ValueError as exc:
            raise bad(f"has a setting out of range: {exc}") from None
    return out
