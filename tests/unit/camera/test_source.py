"""The camera's source read from a real video file: every picture once, in order; the camera's
step on the runner makes them frames, the box on frame 0 only, and with --on-end stop the end
says the work is done (a stop set first reads nothing); a step that fails on a picture is
logged and the next one comes."""

import logging
import threading

import cv2
import numpy as np
import pytest

from roboinfant.camera.core import CameraConfig
from roboinfant.camera.source import Source, open_source
from roboinfant.camera.step import CameraStep
from roboinfant.runtime.step import run_step
from roboinfant.runtime.testing import FakeNode


@pytest.fixture
def video(tmp_path):
    path = str(tmp_path / "clip.avi")
    out = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"MJPG"), 200.0, (64, 48))
    for k in range(5):
        out.write(np.full((48, 64, 3), 40 * k, np.uint8))
    out.release()
    return path


def _camera(cfg: CameraConfig, video: str) -> tuple[FakeNode, Source]:
    node = FakeNode("world_sim")
    source = Source(cfg, open_source(video), logging.getLogger("test"))
    run_step(node, CameraStep(cfg, source))
    return node, source


def test_a_file_is_read_once_in_order_and_its_end_is_the_end(video):
    cfg = CameraConfig(source=video, on_end="stop", box="10,20,30,40", fps=200.0)
    node, source = _camera(cfg, video)
    assert node.stop_event.wait(10.0) and node.finished  # the file ended: the work is done
    frames = node.sent["camera/frame"]
    assert [f.frame_seq for f in frames] == [0, 1, 2, 3, 4]
    assert [f.t for f in frames] == [k / 200.0 for k in range(5)]
    assert frames[0].pointed and frames[0].box.tolist() == [10, 20, 30, 40]
    assert not any(f.pointed or f.box.size for f in frames[1:])
    assert frames[0].image.shape == (cfg.height, cfg.width)
    assert source.cap is None
    node.close()


def test_a_stop_already_set_reads_nothing(video):
    source = Source(CameraConfig(source=video), open_source(video), logging.getLogger("test"))
    stop = threading.Event()
    stop.set()
    assert list(source.pictures(stop)) == []
    source.release()
    assert source.cap is None


def test_a_step_that_fails_on_a_picture_is_logged_and_the_next_comes(video, caplog):
    cfg = CameraConfig(source=video, on_end="stop", fps=200.0)
    node = FakeNode("world_sim")
    step = CameraStep(cfg, Source(cfg, open_source(video), logging.getLogger("test")))
    real = step.take

    def flaky(picture, now):
        if picture.k == 2:
            raise RuntimeError("a bad picture")
        real(picture, now)
    step.take = flaky
    with caplog.at_level(logging.WARNING):
        run_step(node, step)
        assert node.stop_event.wait(10.0) and node.finished
    assert [f.frame_seq for f in node.sent["camera/frame"]] == [0, 1, 3, 4]
    assert "its step failed on an item of its source: RuntimeError('a bad picture')" in caplog.text
    node.close()
