"""A recording split into numbered files (`record --max-size`, `--max-duration`): which files
make the set, in what order, and reading them as one recording.

Each part carries ``roboinfant.split`` metadata (the run's id, its place in the set, the set's
name) right after the file's header, so a reader knows a part from its first records. A set is
given as its directory or as its first file (a later part given alone is read as the file it
is); a file of another run found there, one that is not
a part, and a missing or damaged part are each one line in the recording's problem, and the
rest is read (where a part is missing, the line says where time jumps). Pure file reading: no
bus.
"""

from __future__ import annotations

import glob
import mmap
import os
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

from mcap.records import Header, Metadata

from roboinfant.recording import mcap_salvage as salvage

SPLIT = "roboinfant.split"  # the metadata record of a part: run_id, index, name


def part_name(stem: str, index: int) -> str:
    """The file name of part ``index`` of the set ``stem``."""
    return f"{stem}_{index:04d}.mcap"


def split_meta(path: str) -> dict[str, str] | None:
    """A file's ``roboinfant.split`` metadata from its first records (None: not a part, or
    not a readable MCAP file)."""
    try:
        with open(path, "rb") as fh:
            if fh.read(len(salvage.MAGIC)) != salvage.MAGIC:
                return None
            with mmap.mmap(fh.fileno(), 0, access=mmap.ACCESS_READ) as buf:
                for _pos, record in salvage.walk(buf, []):
                    if isinstance(record, Metadata):
                        if record.name == SPLIT:
                            return dict(record.metadata)
                    elif not isinstance(record, Header):
                        return None  # the metadata comes first: past it, this is no part
    except (OSError, ValueError):
        return None
    return None


@dataclass
class Parts:
    """The files of one set in their order, and what was left out or is missing (lines)."""

    path: str  # as given: the directory or the first file
    files: list[str]
    indexes: list[int]
    notes: list[str] = field(default_factory=list)


def parts_of(path: str) -> Parts | None:
    """The set that ``path`` (a directory, or a part) names; None when ``path`` is a file of
    no set (read as it is). A RecordingError-like ValueError when a directory holds no part."""
    if os.path.isdir(path):
        folder, given = path, None
    else:
        given = split_meta(path)
        if given is None or given.get("index") != "0":
            return None  # a file of no set, or a later part given alone: the file it is
        folder = os.path.dirname(os.path.abspath(path))
    found: dict[str, dict[str, str] | None] = {
        f: split_meta(f) for f in sorted(glob.glob(os.path.join(folder, "*.mcap")))}
    metas = {f: m for f, m in found.items() if m is not None}
    if not metas:
        raise ValueError(f"{path}: holds no part of a split recording (no .mcap file with "
                         f"{SPLIT} metadata)")
    if given is None:  # a directory: the run of its first part
        given = min(metas.values(), key=lambda m: int(m.get("index", "0")))
    run = given.get("run_id", "")
    notes = [f"{f}: not a part of a split recording, left out" for f, m in found.items()
             if m is None]
    ours: dict[int, str] = {}
    for f, m in metas.items():
        if m.get("run_id", "") != run:
            notes.append(f"{f}: a part of another run ({m.get('run_id', '?')}), left out")
            continue
        k = int(m.get("index", "-1"))
        if k in ours:
            notes.append(f"{f}: part {k} again (as {os.path.basename(ours[k])}), left out")
            continue
        ours[k] = f
    order = sorted(ours)
    return Parts(path, [ours[k] for k in order], order, notes)


def read(parts: Parts, rec: Any, reader: Callable[..., Iterator], new_rec: Callable[[str], Any],
         **kw: Any) -> Iterator:
    """Every part's messages through ``reader(file, rec=part_rec, **kw)`` in the set's order; each
    part's damage, a part that cannot be read and a missing part (where time jumps) go into
    ``rec.notes``; the first part's metadata is the set's."""
    rec.notes.extend(parts.notes)
    last_ns, last_k = None, None
    t0 = None
    for f, k in zip(parts.files, parts.indexes, strict=True):
        sub = new_rec(f)
        missing = list(range(0 if last_k is None else last_k + 1, k))
        first = True
        try:
            for item in reader(f, rec=sub, **kw):
                if first:
                    for name, meta in sub.metadata.items():  # read before its messages
                        rec.metadata.setdefault(name, meta)
                    t = _log_time(item)
                    t0 = t if t0 is None else t0
                    if missing and t is not None:
                        since = "the start" if last_ns is None else f"{(last_ns - t0) / 1e9:.3f} s"
                        rec.notes.append(
                            f"{_names(parts, missing)} missing: time jumps from {since} to "
                            f"{(t - t0) / 1e9:.3f} s")
                        missing = []
                    first = False
                t = _log_time(item)
                if t is not None:
                    last_ns = t
                yield item
        except (ValueError, OSError) as exc:  # not an MCAP file any more, or unreadable
            rec.notes.append(f"{f}: cannot be read ({exc}), left out")
        if missing:  # a part with nothing readable after a missing one
            rec.notes.append(f"{_names(parts, missing)} missing")
        problem = sub.problem
        if problem:
            rec.notes.append(problem)
        for name, meta in sub.metadata.items():
            rec.metadata.setdefault(name, meta)
        rec.parts.append(sub)
        last_k = k


def _names(parts: Parts, missing: list[int]) -> str:
    stem = os.path.basename(parts.files[0]).rsplit("_", 1)[0]
    names = ", ".join(part_name(stem, k) for k in missing)
    return f"part{'s' if len(missing) > 1 else ''} {names}"


def _log_time(item: Any) -> int | None:
    """The log time of a reader's item: (channel, message) or (key, log time, bytes)."""
    if len(item) == 2:
        return item[1].log_time
    return item[1]
