"""The Foxglove export: a recording as Foxglove schemas and JSON, read back with the mcap reader."""

import dataclasses
import json
import subprocess
import sys

import numpy as np
import pytest
from mcap.decoder import DecoderFactory as McapDecoderFactory
from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

from roboinfant.messages import msgs, topics
from roboinfant.recording import record
from roboinfant.tools import foxglove_view

CLI = [sys.executable, "-m", "roboinfant.cli"]
ROOT = __file__.rsplit("/tests/", 1)[0]


def _run(frames: int = 6):
    """A short run's messages: frames with their flow, target and candidates, truth, events."""
    rng = np.random.default_rng(1)
    out = []
    for k in range(frames):
        h = dict(t=k / 30, seq=k, frame_seq=k)
        out.append(("camera/frame", msgs.Frame(**h, episode=0, image=rng.integers(
            0, 255, (240, 320), dtype=np.uint8))))
        c = np.stack(np.meshgrid(np.arange(7) * 40 + 40, np.arange(7) * 30 + 50), -1)
        out.append(("tracker/flow", msgs.FlowField(
            **dict(h, t=h["t"] + 0.01), vectors=rng.normal(size=(7, 7, 2)).astype(np.float32),
            sad=np.zeros((7, 7), np.int32), valid=rng.random((7, 7)) > 0.3,
            centers=c.astype(np.float32))))
        out.append(("tracker/target", msgs.TargetObservation(
            **h, found=k % 2 == 0, lost_side="none" if k % 2 == 0 else "left", x=160.0,
            y=100.0, size=30.0, size_level=1, score=0.1)))
        out.append(("tracker/obstacles", msgs.ObstacleCandidates(
            **h, boxes=np.array([[10, 20, 30, 40]], np.float32), scores=np.ones(1, np.float32))))
        out.append(("sim/truth", msgs.SimTruth(
            **h, episode=0, pose=np.array([0.1 * k, 0.05 * k, 0.2 + 0.4 * k]),
            velocity=np.zeros(2),
            wheels=np.zeros(2), env="youth", target=np.array([0.7, 0.1, 0.05]),
            target_box=np.zeros(0, np.float32), obstacles=np.array([[0.4, 0.1, 0.06, 0.3]]),
            obstacle_boxes=np.zeros((1, 4), np.float32), collisions=0)))
        out.append(("arbiter/action", msgs.Action(**h, action=k, source="pursuit")))
    out.append(("sim/event", msgs.SimEvent(t=0.2, seq=0, frame_seq=5, kind="collision",
                                           episode=0, detail="obstacle 0")))
    return out


def _record(path, items, bad: bool = False) -> None:
    w = record.RecordingWriter(str(path))
    for i, (stream, m) in enumerate(items):
        w.write(topics.key(stream), msgs.encode(m), 1_000_000 + i)
        if bad and i == 3:
            w.write(topics.key("tracker/target"), b"\x93not a message", 1_000_000 + i)
        if stream == "arbiter/action":  # a frame's worth: chunks a cut file can keep
            w.flush()
    w.close()


class JsonDecoders(McapDecoderFactory):
    """JSON channels decode as JSON (the protobuf ones through mcap-protobuf-support)."""

    def decoder_for(self, message_encoding, schema):
        return json.loads if message_encoding == "json" else None


def _read(path):
    with open(path, "rb") as fh:
        reader = make_reader(fh, decoder_factories=[DecoderFactory(), JsonDecoders()])
        got = []
        for schema, ch, m, decoded in reader.iter_decoded_messages():
            got.append((schema, ch, m, decoded))
        return got


def test_export_decodes_every_schema_and_keeps_the_image_bytes(tmp_path):
    items = _run()
    src, dst = tmp_path / "run.mcap", tmp_path / "run-foxglove.mcap"
    _record(src, items)
    r = subprocess.run(CLI + ["export", "foxglove", str(src), "-o", str(dst)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    got = _read(dst)
    by_topic: dict[str, list] = {}
    for schema, ch, m, decoded in got:
        by_topic.setdefault(ch.topic, []).append((schema, ch, m, decoded))
    kinds = {t: (v[0][0].name, v[0][1].message_encoding) for t, v in by_topic.items()}
    assert kinds["/r0/camera"] == ("foxglove.RawImage", "protobuf")
    for t in ("/r0/camera/flow", "/r0/camera/target", "/r0/camera/obstacles"):
        assert kinds[t] == ("foxglove.ImageAnnotations", "protobuf")
    assert kinds["/r0/scene"] == ("foxglove.SceneUpdate", "protobuf")
    assert kinds["/r0/tf"] == ("foxglove.FrameTransform", "protobuf")
    assert kinds["/r0/log"] == ("foxglove.Log", "protobuf")
    for t in ("/r0/tracker/flow", "/r0/sim/truth", "/r0/arbiter/action", "/r0/sim/event"):
        schema = json.loads(by_topic[t][0][0].data)
        assert by_topic[t][0][0].encoding == "jsonschema" and kinds[t][1] == "json"
        for *_, decoded in by_topic[t]:
            assert set(decoded) == set(schema["properties"])  # every field, as the schema says
    frames = [m for s, m in items if s == "camera/frame"]
    images = [d for *_, d in by_topic["/r0/camera"]]
    assert len(images) == len(frames)
    for img, fr in zip(images, frames, strict=True):
        assert (img.width, img.height, img.encoding, img.step) == (320, 240, "mono8", 320)
        assert img.data == fr.image.tobytes()
    # the annotations carry their frame's time (the flow was published 10 ms later)
    flow = [d for *_, d in by_topic["/r0/camera/flow"]]
    for ann, fr in zip(flow, frames, strict=True):
        ts = ann.points[0].timestamp
        assert ts.seconds + ts.nanos * 1e-9 == pytest.approx(fr.t, abs=1e-9)
        valid = int(next(m for s, m in items if s == "tracker/flow"
                         and m.frame_seq == fr.frame_seq).valid.sum())
        assert len(ann.points[0].points) == 2 * valid
    scene = by_topic["/r0/scene"][-1][3]
    ids = [e.id for e in scene.entities]
    assert ids == ["robot", "ball", "obstacles"] and len(scene.entities[2].cylinders) == 1
    # the conventions a viewer reads: world -> base_link at the robot's pose, the heading as a
    # unit quaternion about z (yaw = 2 atan2(z, w)), the scene in metres in the world frame
    truths = [m for s, m in items if s == "sim/truth"]
    for (*_, tf), (*_, sc), tr in zip(by_topic["/r0/tf"], by_topic["/r0/scene"], truths,
                                      strict=True):
        x, y, th = tr.pose
        assert (tf.parent_frame_id, tf.child_frame_id) == ("world", "base_link")
        assert (tf.translation.x, tf.translation.y, tf.translation.z) == pytest.approx((x, y, 0))
        for q in (tf.rotation, sc.entities[0].arrows[0].pose.orientation,
                  sc.entities[0].cylinders[0].pose.orientation):
            assert (q.x, q.y) == (0, 0) and q.z ** 2 + q.w ** 2 == pytest.approx(1.0)
            assert 2 * np.arctan2(q.z, q.w) == pytest.approx(th)
        robot, ball, obstacles = sc.entities
        assert robot.frame_id == ball.frame_id == obstacles.frame_id == "world"
        p = robot.arrows[0].pose.position
        assert (p.x, p.y) == pytest.approx((x, y))
        bx, by, br = tr.target
        p = ball.spheres[0].pose.position
        assert (p.x, p.y, p.z, ball.spheres[0].size.x) == pytest.approx((bx, by, br, 2 * br))
        ox, oy, orad, oh = tr.obstacles[0]
        c = obstacles.cylinders[0]
        assert (c.pose.position.x, c.pose.position.y, c.pose.position.z) == pytest.approx(
            (ox, oy, oh / 2))
        assert (c.size.x, c.size.z) == pytest.approx((2 * orad, oh))
    log = by_topic["/r0/log"][0][3]
    assert "collision" in log.message and log.level == 3  # WARNING
    assert dst.with_suffix(".mcap.part").exists() is False


def test_export_of_damaged_and_wrong_inputs(tmp_path):
    src, dst = tmp_path / "run.mcap", tmp_path / "out.mcap"
    _record(src, _run(), bad=True)
    r = subprocess.run(CLI + ["export", "foxglove", str(src), "-o", str(dst)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "skipped an undecodable message" in r.stderr and "tracker/target" in r.stderr
    whole = len(_read(dst))
    cut = tmp_path / "cut.mcap"
    data = src.read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3])
    r = subprocess.run(CLI + ["export", "foxglove", str(cut), "-o", str(dst)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 1 and "exported every readable message" in r.stderr
    assert 0 < len(_read(dst)) < whole  # what came before the damage is kept
    keep = dst.read_bytes()
    junk = tmp_path / "junk.mcap"
    junk.write_bytes(b"not an mcap file at all")
    for argv, words in (([str(junk), "-o", str(dst)], "junk.mcap"),
                        ([str(tmp_path / "none.mcap"), "-o", str(dst)], "none.mcap"),
                        ([str(src), "-o", str(src)], "overwrite its own recording"),
                        ([str(src), "-o", str(tmp_path / "no" / "x.mcap")], "no directory")):
        r = subprocess.run(CLI + ["export", "foxglove", *argv], capture_output=True, text=True,
                           timeout=60)
        assert r.returncode == 1 and words in r.stderr, r.stderr
        assert len(r.stderr.strip().splitlines()) == 1
    assert dst.read_bytes() == keep  # a failed export leaves the earlier one alone


def test_json_schema_matches_every_message_type():
    from tests.unit.shared.samples import samples
    for m in samples():
        schema = foxglove_view.json_schema(type(m))
        doc = foxglove_view.as_json(m)
        assert set(doc) == set(schema["properties"]) == set(schema["required"])
        json.dumps(doc)  # serialisable as it stands


def test_video_has_one_picture_per_frame_in_the_window(tmp_path):
    import cv2
    src = tmp_path / "run.mcap"
    _record(src, _run(12))
    for extra, want, kind in (([], 12, "mp4"), (["--start", "0.1", "--end", "0.25"], 5, "mp4"),
                              ([], 12, "webm")):
        out = tmp_path / f"v{want}.{kind}"
        r = subprocess.run(CLI + ["video", str(src), "-o", str(out), *extra],
                           capture_output=True, text=True, timeout=60)
        assert r.returncode == 0 and f"wrote {want} frames" in r.stdout, r.stderr
        cap = cv2.VideoCapture(str(out))
        try:
            assert cap.isOpened()
            pics = []
            while (got := cap.read())[0]:
                pics.append(got[1])
            assert len(pics) == want  # decoded back, one by one
            assert pics[0].shape == (480, 640, 3)  # twice the camera's size
        finally:
            cap.release()


def _video_writes(tmp_path, items, frames: int) -> None:
    """``items`` recorded and made a video through the CLI: exit 0, ``frames`` frames."""
    src, out = tmp_path / "run.mcap", tmp_path / "v.mp4"
    _record(src, items)
    r = subprocess.run(CLI + ["video", str(src), "-o", str(out)], capture_output=True,
                       text=True, timeout=60)
    assert r.returncode == 0 and f"wrote {frames} frames" in r.stdout, r.stderr


def test_video_leaves_out_a_frame_with_an_empty_image(tmp_path):
    """A frame of 0 x 0 pixels (valid on the wire) has nothing to show: left out, not a
    traceback from OpenCV."""
    import dataclasses
    items = _run(4)
    i = [k for k, (stream, _m) in enumerate(items) if stream == "camera/frame"][1]
    items[i] = ("camera/frame", dataclasses.replace(items[i][1], image=np.zeros((0, 0),
                                                                                np.uint8)))
    _video_writes(tmp_path, items, 3)


def test_video_draws_what_lies_far_off_the_picture(tmp_path):
    """A target at x = 1e300 px and candidates a 1e30 px wide (finite, so valid messages) are
    drawn off the picture, not an OpenCV error on 32-bit coordinates."""
    import dataclasses
    items = []
    for stream, m in _run(3):
        if stream == "tracker/target":
            m = dataclasses.replace(m, found=True, x=1e300, y=-1e300, size=1e300)
        elif stream == "tracker/obstacles":
            m = dataclasses.replace(m, boxes=np.array([[1e30, -1e30, 1e30, 5]], np.float32))
        items.append((stream, m))
    _video_writes(tmp_path, items, 3)


def test_video_fits_frames_of_another_size_into_the_first(tmp_path):
    """A video has one size: pictures of another size are fitted into it (aspect kept) and
    counted, not handed to the encoder to be dropped with a warning."""
    import cv2

    from roboinfant.recording import video
    wide = np.full((48, 64, 3), 200, np.uint8)
    tall = np.full((40, 20, 3), 90, np.uint8)
    out = tmp_path / "mixed.mp4"
    assert video.write_video(str(out), iter([wide] * 6 + [tall] * 4)) == (10, 4)
    cap = cv2.VideoCapture(str(out))
    try:
        pics = []
        while (got := cap.read())[0]:
            pics.append(got[1])
    finally:
        cap.release()
    assert len(pics) == 10 and all(p.shape == (48, 64, 3) for p in pics)
    last = pics[-1][:, :, 0].astype(int)
    assert abs(last[24, 32] - 90) < 20 and last[24, 2] < 20  # centred, black beside it
    fitted = video.fit_into(tall, 64, 48)
    assert fitted.shape == (48, 64, 3) and (fitted[:, 20:44] == 90).all()


def test_the_obstacle_memory_is_drawn_in_the_video_and_the_3d_scene():
    """The remembered obstacles (tracker/obstacles' memory) show in the video's top-view panel
    and as rings in the robot's frame in Foxglove's scene; where a box meets the floor, a line."""
    from roboinfant.recording import video
    frame = msgs.Frame(t=0.0, seq=0, frame_seq=5, image=np.full((240, 320), 128, np.uint8),
                       episode=0)
    none = msgs.ObstacleCandidates(t=0.0, seq=0, frame_seq=5, boxes=np.zeros((0, 4), np.float32),
                                   scores=np.zeros(0, np.float32))
    some = dataclasses.replace(
        none, boxes=np.array([[100, 50, 40, 60]], np.float32), scores=np.ones(1, np.float32),
        base=np.array([110.0], np.float32),
        memory=np.array([[2.0, 0.5, 0.2, 0], [1.0, -1.5, 0.3, 200]], np.float32))
    plain = video.annotate(video.View(frame=frame, obstacles=none))
    drawn = video.annotate(video.View(frame=frame, obstacles=some))
    panel = (slice(480 - video.PANEL - 2, 478), slice(640 - video.PANEL - 2, 638))
    assert (drawn[panel] != plain[panel]).any(axis=-1).sum() > 50
    assert (drawn[220, 200:280] != plain[220, 200:280]).any()  # the base line at row 110 (x2)
    from mcap.records import Schema
    scene = foxglove_view.memory_scene(some)
    sc = scene.get_schema()
    decode = DecoderFactory().decoder_for("protobuf", Schema(id=1, name=sc.name,
                                                             encoding=sc.encoding, data=sc.data))
    ent = decode(scene.encode()).entities[0]
    assert ent.frame_id == "base_link" and len(ent.cylinders) == 2
    assert ent.cylinders[0].pose.position.x == pytest.approx(0.5)  # 2 camera heights of 0.25 m
    assert ent.cylinders[0].color.a > ent.cylinders[1].color.a  # the old one fainter
