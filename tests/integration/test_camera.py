"""`roboinfant run camera`: a real camera's frames (here a video file the test writes) in
world_sim's place, and the tracker's flow on them; a missing or unreadable source is one line."""

import os
import subprocess
import sys

import cv2
import numpy as np
import pytest

from roboinfant.runtime import bus
from tests.integration.harness import Collector, Up, free_endpoint

CLI = [sys.executable, "-m", "roboinfant.cli"]
SHIFT = 2  # px the picture moves right each frame
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


@pytest.fixture(scope="module")
def video(tmp_path_factory):
    """90 frames at 30 fps of a textured picture sliding SHIFT px right a frame (MJPG)."""
    path = str(tmp_path_factory.mktemp("camera") / "slide.avi")
    rng = np.random.default_rng(0)
    wide = cv2.GaussianBlur(rng.integers(0, 256, (240, 320 + 90 * SHIFT), dtype=np.uint8),
                            (0, 0), 1.5)
    wide = cv2.normalize(wide, None, 0, 255, cv2.NORM_MINMAX)
    out = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (320, 240))
    assert out.isOpened()
    for k in range(90):
        x0 = 90 * SHIFT - k * SHIFT  # the window moves left: the picture in it moves right
        out.write(cv2.cvtColor(wide[:, x0:x0 + 320], cv2.COLOR_GRAY2BGR))
    out.release()
    return path


def test_a_video_files_frames_reach_the_tracker_and_its_flow_finds_the_shift(video):
    graph = os.path.join(ROOT, "compose", "camera.toml")
    with Up(graph, "--camera-args", f"--source {video} --box 140,100,40,40",
            "--duration", "600") as up:
        col = Collector(up.session(), ["camera/frame", "tracker/flow", "tracker/target"])
        col.wait(lambda m: len(m["tracker/flow"]) >= 40, timeout=60)
        frames = col.snapshot("camera/frame")
        flows = col.snapshot("tracker/flow")
        seen = col.snapshot("tracker/target")
        col.close()
        # the file ends (--on-end stop): the camera stops and is not started again
        up.wait_line(r"camera finished \(its source ended\); not restarting it", timeout=30)
        assert up.stop() == 0
    assert not [ln for ln in up.lines if "restart 1/" in ln]
    assert frames[0].image.shape == (240, 320) and frames[0].image.dtype == np.uint8
    first = frames[0].frame_seq  # (the collector may join after the tracker did)
    assert [f.frame_seq for f in frames] == list(range(first, first + len(frames)))
    dx = np.concatenate([f.vectors[..., 0][f.valid] for f in flows if f.frame_seq > 0])
    dy = np.concatenate([f.vectors[..., 1][f.valid] for f in flows if f.frame_seq > 0])
    assert len(dx) > 100
    assert abs(np.median(dx) - SHIFT) < 0.5 and abs(np.median(dy)) < 0.5
    # the box pointed out in frame 0 started the target routine: it follows the patch right
    found = [(s.frame_seq, s.x) for s in seen if s.found]
    assert len(found) > 0.9 * len(seen) > 30
    (k0, x0), (k1, x1) = found[0], found[-1]
    assert abs((x1 - x0) / (k1 - k0) - SHIFT) < 0.5


def test_a_missing_or_unreadable_source_is_one_line(tmp_path):
    r = subprocess.run(CLI + ["run", "camera", "--source", str(tmp_path / "nope.avi")],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "nope.avi: no such file or device" in r.stderr.strip().splitlines()[-1]
    junk = tmp_path / "junk.avi"
    junk.write_bytes(b"not a video" * 100)
    ep = free_endpoint()
    router = bus.open_session(bus.BusConfig(mode="router", listen=(ep,)))
    try:
        r = subprocess.run(CLI + ["run", "camera", "--source", str(junk), "--connect", ep],
                           capture_output=True, text=True, timeout=60)
    finally:
        router.close()
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "junk.avi: cannot open it" in r.stderr.strip().splitlines()[-1]
    bad = subprocess.run(CLI + ["run", "camera", "--box", "1,2,3"], capture_output=True,
                         text=True, timeout=60)
    assert bad.returncode == 2 and "--box '1,2,3'" in bad.stderr
