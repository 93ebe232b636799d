"""Many messages decoded at once into columns (``columns.decode_columns``) against
``msgs.decode_fields`` a message at a time: every message it keeps kept with the same values,
and the others kept only when their named fields are sound (the rest is not read)."""

import dataclasses

import msgpack
import numpy as np
import pytest

from roboinfant.messages import columns, msgs
from tests.unit.shared.messages.test_msgs import _mutations
from tests.unit.shared.messages.test_wire import _field_changes
from tests.unit.shared.samples import samples


def _one(data, cls, names, finite):
    """decode_fields' fields of a payload, or None when it refuses it."""
    try:
        return msgs.decode_fields(data, cls, names, finite)
    except msgs.MessageError:
        return None


def _named_only(data, names):
    """The payload with only ``_type``, ``_v`` and ``names`` (the others' bytes as they are,
    also a text that is not UTF-8); None if it is no msgpack map of text keys."""
    try:
        raw = msgpack.unpackb(data, strict_map_key=False, unicode_errors="surrogateescape")
    except Exception:
        return None
    if not isinstance(raw, dict) or not all(isinstance(k, str) for k in raw):
        return None
    return msgpack.packb({k: v for k, v in raw.items() if k in {"_type", "_v", *names}},
                         unicode_errors="surrogateescape")


def _rows(decoded: columns.Decoded, names):
    """(place, fields) of every message in the columns, in input order."""
    rows = []
    for group in decoded.groups:
        for r, place in enumerate(group.index.tolist()):
            rows.append((place, {n: group.values[n][r] for n in names}))
    return sorted(rows, key=lambda row: row[0])


def _same(a, b) -> bool:
    if isinstance(a, np.ndarray) or isinstance(b, np.ndarray):
        return (a.dtype == b.dtype and a.shape == b.shape
                and a.tobytes() == b.tobytes())
    return type(a) is type(b) and a == b


@pytest.mark.parametrize("msg", samples(), ids=lambda m: m.TYPE)
def test_columns_keep_what_decode_fields_keeps(msg):
    cls = type(msg)
    names = tuple(f.name for f in dataclasses.fields(cls))
    good = msgs.encode(msg)
    rng = np.random.default_rng(11)
    payloads = [good, *_field_changes(good), *_mutations(rng, good, 600), good]
    for pick in (names[2:4], names[-2:], names):
        for finite in (True, False):
            got = columns.decode_columns(payloads, cls, pick, finite)
            rows = dict(_rows(got, pick))
            assert sorted([*got.bad, *rows]) == list(range(len(payloads)))
            unread = 0  # payloads that are no msgpack map at all: never kept
            for i, data in enumerate(payloads):
                want = _one(data, cls, pick, finite)
                if want is None:  # refused whole: kept only if its named fields are sound
                    named = _named_only(data, pick)
                    unread += named is None
                    want = None if named is None else _one(named, cls, pick, finite)
                assert (i in rows) == (want is not None), (i, data)
                if want is not None:
                    assert all(_same(rows[i][n], want[n]) for n in pick), (rows[i], want)
            assert unread and len(rows) > 2 and len(got.bad) > unread  # each kind was seen


def test_messages_of_other_shapes_are_a_group_of_their_own_after_the_first():
    def flow(rows, k):
        return msgs.encode(msgs.FlowField(
            t=0.0, seq=k, frame_seq=k, vectors=np.full((rows, 7, 2), k, np.float32),
            sad=np.zeros((rows, 7), np.int32), valid=np.ones((rows, 7), bool),
            centers=np.zeros((rows, 7, 2), np.float32)))
    views = [memoryview(flow(r, k)) for k, r in enumerate([7, 7, 5, 7, 5])]
    got = columns.decode_columns(views, msgs.FlowField, ("frame_seq", "vectors"))
    assert [g.index.tolist() for g in got.groups] == [[0, 1, 3], [2, 4]]
    assert got.groups[0].values["vectors"].shape == (3, 7, 7, 2)
    assert got.groups[0].values["frame_seq"] == [0, 1, 3]
    assert got.groups[1].values["vectors"][1, 0, 0, 0] == 4
    assert not got.bad
