"""The camera's source read from a real video file: every picture once, in order, the box on
frame 0 only; with --on-end stop the end says the work is done, a stop set first says not."""

import logging
import threading

import cv2
import numpy as np
import pytest

from roboinfant.camera.core import CameraConfig
from roboinfant.camera.source import Source, open_source


@pytest.fixture
def video(tmp_path):
    path = str(tmp_path / "clip.avi")
    out = cv2.VideoWriter(path, cv2.VideoWriter_fourcc(*"MJPG"), 200.0, (64, 48))
    for k in range(5):
        out.write(np.full((48, 64, 3), 40 * k, np.uint8))
    out.release()
    return path


def test_a_file_is_read_once_in_order_and_its_end_is_the_end(video):
    cfg = CameraConfig(source=video, on_end="stop", box="10,20,30,40", fps=200.0)
    source = Source(cfg, open_source(video), logging.getLogger("test"))
    frames = []
    assert source.run(threading.Event(), frames.append) is True
    assert [f.frame_seq for f in frames] == [0, 1, 2, 3, 4]
    assert frames[0].pointed and frames[0].box.tolist() == [10, 20, 30, 40]
    assert not any(f.pointed or f.box.size for f in frames[1:])
    assert frames[0].image.shape == (cfg.height, cfg.width)
    assert source.cap is None


def test_a_stop_already_set_reads_nothing(video):
    source = Source(CameraConfig(source=video), open_source(video), logging.getLogger("test"))
    stop = threading.Event()
    stop.set()
    frames = []
    assert source.run(stop, frames.append) is False and frames == []
    source.release()
    assert source.cap is None
