"""msgs' typed wire decoding (msgspec, ``roboinfant.messages.wire``) against its checked Python
path: the same message or the same error for every input, and the same bytes out of ``encode``."""

import dataclasses

import msgpack
import numpy as np
import pytest

from roboinfant.messages import msgs
from tests.unit.shared.messages.test_msgs import _mutations
from tests.unit.shared.samples import samples

ODD = [None, True, False, 0, -1, 1, 2.5, -0.0, float("nan"), float("inf"), -float("inf"),
       2**62, 2**62 + 1, 2**63, -2**63, 1.7e308, 1.79e308, "", "x", "x" * 5000, "none", b"y",
       [], [1], [7, 7, 2], {}, {"a": 1}, {"a": -1}, {"a": True}, {1: 2}]


def _outcome(fn, *args):
    """What a decoder makes of the input: the message's fields, or its error's text."""
    try:
        got = fn(*args)
    except msgs.MessageError as exc:
        return ("error", str(exc))
    items = (dataclasses.asdict(got) if dataclasses.is_dataclass(got) else got).items()
    return ("ok", type(got).__name__, tuple(
        (k, v.dtype.str, v.shape, v.tobytes()) if isinstance(v, np.ndarray) else (k, type(v), v)
        for k, v in sorted(items)))


def _same(a, b) -> bool:  # NaN-safe equality of outcomes
    return repr(a) == repr(b)


def _field_changes(good: bytes):
    """Wire bytes with one field (or one array's key) replaced, added or removed."""
    raw = msgpack.unpackb(good)
    for key in list(raw):
        for odd in ODD:
            yield msgpack.packb({**raw, key: odd})
        yield msgpack.packb({k: v for k, v in raw.items() if k != key})
        if isinstance(raw[key], dict) and "dtype" in raw[key]:
            arr = raw[key]
            for part in ("dtype", "shape", "data"):
                for odd in ODD + ["<f8", "|u1", "<i4", [-1], [1 << 25], [1, True], [1.0],
                                  arr["data"][:-1], arr["data"] + b"\0" * 8,
                                  np.full(len(arr["data"]) // 4, np.nan, "<f4").tobytes()]:
                    yield msgpack.packb({**raw, key: {**arr, part: odd}})
                yield msgpack.packb({**raw, key: {k: v for k, v in arr.items() if k != part}})
            yield msgpack.packb({**raw, key: {**arr, "extra": 1}})
    yield msgpack.packb({**raw, "extra": 1})
    yield msgpack.packb([raw])


@pytest.mark.parametrize("msg", samples(), ids=lambda m: m.TYPE)
def test_typed_decoding_agrees_with_the_checked_path(msg):
    cls = type(msg)
    good = msgs.encode(msg)
    rng = np.random.default_rng(hash(msg.TYPE) % 2**32)
    inputs = [good, *_field_changes(good), *_mutations(rng, good, 3000)]
    outcomes = set()
    for data in inputs:
        want = _outcome(msgs._decode_checked, data, cls)
        assert _same(_outcome(msgs.decode, data, cls), want), data
        assert _same(_outcome(msgs.decode, data), _outcome(msgs._decode_checked, data)), data
        outcomes.add(want[0])
    assert outcomes == {"ok", "error"}


@pytest.mark.parametrize("msg", samples(), ids=lambda m: m.TYPE)
def test_decoding_some_fields_agrees_with_the_checked_path(msg):
    cls = type(msg)
    names = tuple(f.name for f in dataclasses.fields(cls))
    good = msgs.encode(msg)
    rng = np.random.default_rng(7)
    for data in [good, *_field_changes(good), *_mutations(rng, good, 1000)]:
        for pick in (names[2:4], names[-2:], names):
            for finite in (True, False):
                assert _same(_outcome(msgs.decode_fields, data, cls, pick, finite),
                             _outcome(msgs._decode_fields_checked, data, cls, pick, finite))


def test_good_messages_take_the_typed_path(monkeypatch):
    def checked(*args):
        raise AssertionError("a good message went to the checked path")
    monkeypatch.setattr(msgs, "_decode_checked", checked)
    monkeypatch.setattr(msgs, "_decode_fields_checked", checked)
    for msg in samples():
        assert msgs.encode(msgs.decode(msgs.encode(msg))) == msgs.encode(msg)
        msgs.decode_fields(msgs.encode(msg), type(msg), ("t", "frame_seq"))


def _array_variants(msg):
    """The message, and with each array given otherwise: a strided view, another dtype, a
    list, a 0-d array (encode converts them as np.ascontiguousarray does)."""
    yield msg
    for f in dataclasses.fields(msg):
        value = getattr(msg, f.name)
        if isinstance(value, np.ndarray) and value.size:
            twice = np.repeat(value, 2, axis=0)[::2]
            for other in (twice, value.astype(np.float64), value.tolist(), value.ravel()[0]):
                yield dataclasses.replace(msg, **{f.name: other})


def test_encoding_writes_the_bytes_msgpack_wrote():
    for msg in (v for m in samples() for v in _array_variants(m)):
        out = {"_type": msg.TYPE, "_v": msgs.SCHEMA_VERSION}
        for name, spec in msgs.specs(type(msg)).items():
            value = getattr(msg, name)
            if spec.kind == "array":
                arr = np.ascontiguousarray(np.asarray(value), dtype=spec.dtype)
                value = {"dtype": arr.dtype.str, "shape": list(arr.shape), "data": arr.tobytes()}
            out[name] = value
        assert msgs.encode(msg) == msgpack.packb(out, use_bin_type=True), msg.TYPE
        out["seq"] = 2**40 + 7  # a publisher's counter in place of the message's own
        assert msgs.encode(msg, seq=2**40 + 7) == msgpack.packb(out, use_bin_type=True)


def test_decoded_arrays_never_share_a_buffer_the_caller_may_change():
    frame = samples()[0]
    buf = bytearray(msgs.encode(frame))
    back = msgs.decode(buf, msgs.Frame)
    part = msgs.decode_fields(memoryview(buf), msgs.Frame, ("image",))["image"]
    buf[-1] ^= 0xFF  # the image's last byte
    assert np.array_equal(back.image, frame.image) and np.array_equal(part, frame.image)
    assert not back.image.flags.writeable
