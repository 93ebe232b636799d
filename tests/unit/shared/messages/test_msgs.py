import dataclasses

import msgpack
import numpy as np
import pytest

from roboinfant.messages import msgs
from tests.unit.shared.samples import samples


def test_every_type_has_a_sample():
    assert {type(m) for m in samples()} == set(msgs.MESSAGE_TYPES.values())


@pytest.mark.parametrize("msg", samples(), ids=lambda m: m.TYPE)
def test_round_trip(msg):
    data = msgs.encode(msg)
    back = msgs.decode(data, type(msg))
    assert msgs.encode(back) == data
    for f in dataclasses.fields(msg):
        a, b = getattr(msg, f.name), getattr(back, f.name)
        if isinstance(a, np.ndarray):
            assert a.dtype == b.dtype and np.array_equal(a, b)
        else:
            assert a == b


def test_an_event_from_before_the_box_field_decodes_with_an_empty_box():
    raw = msgpack.unpackb(msgs.encode(samples()[7]), raw=False)
    del raw["box"]
    ev = msgs.decode(msgpack.packb(raw, use_bin_type=True), msgs.SimEvent)
    assert ev.box.size == 0 and ev.kind == "contact"


def test_wrong_type_is_rejected():
    frame, flow = samples()[:2]
    with pytest.raises(msgs.MessageError, match="wants FlowField"):
        msgs.decode(msgs.encode(frame), msgs.FlowField)


@pytest.mark.parametrize("change,match", [
    (lambda m: m.update(_v=99), "schema version"),
    (lambda m: m.update(action=25), "above"),
    (lambda m: m.update(action=True), "not an int"),
    (lambda m: m.update(t=float("nan")), "not finite"),
    (lambda m: m.update(extra=1), "unknown fields"),
    (lambda m: m.pop("source"), "missing field"),
    (lambda m: m.update(_type="Nope"), "unknown message type"),
])
def test_invalid_fields(change, match):
    raw = msgpack.unpackb(msgs.encode(samples()[5]))
    change(raw)
    with pytest.raises(msgs.MessageError, match=match):
        msgs.decode(msgpack.packb(raw))


def test_array_checks():
    raw = msgpack.unpackb(msgs.encode(samples()[1]))
    bad_shape = dict(raw, vectors={**raw["vectors"], "shape": [7, 7, 3]})
    with pytest.raises(msgs.MessageError, match="shape"):
        msgs.decode(msgpack.packb(bad_shape))
    short = dict(raw, vectors={**raw["vectors"], "data": raw["vectors"]["data"][:-4]})
    with pytest.raises(msgs.MessageError, match="length"):
        msgs.decode(msgpack.packb(short))
    nan = np.full((7, 7, 2), np.nan, np.float32).tobytes()
    with pytest.raises(msgs.MessageError, match="non-finite"):
        msgs.decode(msgpack.packb(dict(raw, vectors={**raw["vectors"], "data": nan})))


def _mutations(rng, good: bytes, n: int):
    for k in range(n):
        kind = k % 5
        b = bytearray(good)
        if kind == 0:
            yield rng.bytes(int(rng.integers(0, 64)))
        elif kind == 1:
            for _ in range(int(rng.integers(1, 8))):
                b[int(rng.integers(len(b)))] = int(rng.integers(256))
            yield bytes(b)
        elif kind == 2:
            yield bytes(b[: int(rng.integers(len(b)))])
        elif kind == 3:
            i = int(rng.integers(len(b)))
            yield bytes(b[:i] + rng.bytes(int(rng.integers(1, 16))) + b[i:])
        else:
            obj = [None, 1, -1, 2.5, "x", b"y", [1], {"a": 1}, True][int(rng.integers(9))]
            raw = msgpack.unpackb(good)
            key = list(raw)[int(rng.integers(len(raw)))]
            raw[key] = obj
            yield msgpack.packb(raw)


@pytest.mark.parametrize("msg", samples(), ids=lambda m: m.TYPE)
def test_fuzzed_decoding_only_raises_message_error(msg):
    rng = np.random.default_rng(hash(msg.TYPE) % 2**32)
    good = msgs.encode(msg)
    ok = 0
    for data in _mutations(rng, good, 10_000):
        try:
            msgs.decode(data, type(msg))
            ok += 1
        except msgs.MessageError:
            pass
    assert ok < 10_000  # the mutations do break messages


def test_json_schema_lists_every_field():
    for cls in msgs.MESSAGE_TYPES.values():
        schema = msgs.json_schema(cls)
        assert set(schema["required"]) == {f.name for f in dataclasses.fields(cls)} | {
            "_type", "_v"}


def test_the_quick_constructors_keep_the_dataclass_signature_and_defaults():
    import inspect
    for cls in msgs.MESSAGE_TYPES.values():
        params = list(inspect.signature(cls.__init__).parameters.values())[1:]
        assert [p.name for p in params] == [f.name for f in dataclasses.fields(cls)]
        assert [p.default is inspect.Parameter.empty for p in params] == [
            f.default_factory is dataclasses.MISSING for f in dataclasses.fields(cls)]
    for msg in samples():
        again = type(msg)(*(getattr(msg, f.name) for f in dataclasses.fields(msg)))
        assert msgs.encode(again) == msgs.encode(msg)
        with pytest.raises(dataclasses.FrozenInstanceError):
            again.t = 2.0
    a, b = (msgs.SimEvent(t=0.0, seq=0, frame_seq=1, kind="reset", episode=0, detail="")
            for _ in range(2))
    assert a.box.shape == (0,) and a.box is not b.box  # a new default each time
    assert msgs.ResetRequest(t=0.0, seq=0, frame_seq=-1).seed == -1
    with pytest.raises(TypeError, match="missing"):
        msgs.Frame(t=0.0)


@pytest.mark.parametrize("n", [1, 3, 16, 32, 33, 400])
def test_a_non_finite_value_anywhere_is_refused_in_small_and_large_float_arrays(n):
    # up to codegen.FEW_VALUES values they are checked one by one in Python, above by numpy
    for where in (0, n - 1, n // 2):
        for bad in (np.nan, np.inf, -np.inf):
            values = np.arange(n, dtype=np.float64)
            values[where] = bad
            raw = msgpack.unpackb(msgs.encode(_truth()), raw=False)
            raw["target"] = {"dtype": "<f8", "shape": [n], "data": values.tobytes()}
            with pytest.raises(msgs.MessageError, match="'target' holds non-finite"):
                msgs.decode(msgpack.packb(raw))
            vectors = np.zeros((1, n, 2), np.float32)
            vectors.reshape(-1)[2 * where + 1] = bad
            flow = msgs.FlowField(t=0.0, seq=0, frame_seq=0, vectors=vectors,
                                  sad=np.zeros((0, 0), np.int32), valid=np.zeros((0, 0), bool),
                                  centers=np.zeros((0, 0, 2), np.float32))
            with pytest.raises(msgs.MessageError, match="'vectors' holds non-finite"):
                msgs.decode(msgs.encode(flow))
    fine = np.linspace(-3e38, 3e38, 2 * n).astype(np.float32).reshape(1, n, 2)
    flow = msgs.FlowField(t=0.0, seq=0, frame_seq=0, vectors=fine,
                          sad=np.zeros((1, n), np.int32), valid=np.zeros((1, n), bool),
                          centers=np.zeros((1, n, 2), np.float32))
    assert np.array_equal(msgs.decode(msgs.encode(flow)).vectors, fine)


def test_empty_arrays_decode_to_one_kept_array_per_shape_that_holds_no_message():
    truth = dataclasses.replace(_truth(), obstacles=np.zeros((0, 4)),
                                obstacle_boxes=np.zeros((0, 4), np.float32))
    data = msgs.encode(truth)
    a, b = msgs.decode(data), msgs.decode(bytes(data))
    assert a.obstacles is b.obstacles and a.obstacles.shape == (0, 4)
    assert a.obstacles.dtype == np.float64 and not a.obstacles.flags.writeable
    assert a.obstacles.base is not None and len(a.obstacles.base) == 0
    assert a.pose is not b.pose  # arrays with values are the message's own
    for k in range(1, 40):  # many shapes: each decodes right, a few are kept
        flow = msgs.FlowField(t=0.0, seq=0, frame_seq=0, vectors=np.zeros((0, k, 2), np.float32),
                              sad=np.zeros((0, k), np.int32), valid=np.zeros((0, k), bool),
                              centers=np.zeros((0, k, 2), np.float32))
        got = msgs.decode(msgs.encode(flow))
        assert got.sad.shape == (0, k) and got.valid.dtype == bool and got.sad.dtype == np.int32


def test_arrays_that_name_one_dimension_must_agree_on_it():
    """A flow's four grids share their rows and columns, candidates' boxes and scores their
    number, a world's obstacles and their boxes theirs: a message whose arrays disagree is
    refused by name (consumers zip them: a video or an export died of one)."""
    g = dict(t=0.0, seq=0, frame_seq=0)
    flow = msgs.FlowField(**g, vectors=np.zeros((3, 3, 2), np.float32),
                          sad=np.zeros((3, 3), np.int32), valid=np.zeros((3, 3), bool),
                          centers=np.zeros((3, 3, 2), np.float32))
    assert msgs.decode(msgs.encode(flow)).valid.shape == (3, 3)
    cases = [(dataclasses.replace(flow, valid=np.zeros((2, 2), bool)),
              r"field 'valid' has shape \(2, 2\): its rows is 2, field 'vectors''s 3"),
             (dataclasses.replace(flow, centers=np.zeros((3, 7, 2), np.float32)),
              r"field 'centers' has shape \(3, 7, 2\): its cols is 7, field 'vectors''s 3"),
             (msgs.ObstacleCandidates(**g, boxes=np.zeros((2, 4), np.float32),
                                      scores=np.zeros(3, np.float32)), "its n is 3"),
             (dataclasses.replace(_truth(), obstacles=np.zeros((1, 4)),
                                  obstacle_boxes=np.zeros((0, 4), np.float32)), "its n is 0")]
    for msg, message in cases:
        for decode in (msgs.decode, msgs._decode_checked):
            with pytest.raises(msgs.MessageError, match=message):
                decode(msgs.encode(msg))
    with pytest.raises(msgs.MessageError, match="its rows is 2"):
        msgs.decode_fields(msgs.encode(cases[0][0]), msgs.FlowField, ("vectors", "valid"))
    assert msgs.decode_fields(msgs.encode(cases[0][0]), msgs.FlowField, ("vectors",))


def _truth() -> msgs.SimTruth:
    return next(m for m in samples() if isinstance(m, msgs.SimTruth))
