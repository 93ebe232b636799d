"""The camera's pure core: any captured picture as the tracker's frame, and its settings."""

import numpy as np
import pytest

from roboinfant.camera.core import CameraConfig, parse_box, to_frame


def test_colour_grey_and_other_sizes_become_a_320x240_grey_frame():
    bgr = np.zeros((480, 640, 3), np.uint8)
    bgr[..., 1] = 200  # green
    out = to_frame(bgr, 320, 240)
    assert out.shape == (240, 320) and out.dtype == np.uint8 and 100 < out.mean() < 130
    grey = np.full((240, 320), 7, np.uint8)
    assert np.array_equal(to_frame(grey, 320, 240), grey)
    assert to_frame(np.zeros((100, 100, 4), np.uint8), 64, 48).shape == (48, 64)


def test_boxes_and_settings_are_checked_by_name(tmp_path):
    assert parse_box("").size == 0 and parse_box("1,2,30,40").tolist() == [1, 2, 30, 40]
    for bad in ("1,2,3", "a,b,c,d", "1,2,0,4", "1,2,nan,4"):
        with pytest.raises(ValueError, match="--box"):
            parse_box(bad)
    with pytest.raises(ValueError, match="no such file or device"):
        CameraConfig(source=str(tmp_path / "nope.avi")).validate()
    CameraConfig(source=str(tmp_path / "nope.avi"), on_end="wait").validate()  # waits for it
    CameraConfig(source="0").validate()  # a device is tried when the service opens it
    with pytest.raises(ValueError, match="--on-end"):
        CameraConfig(on_end="loop").validate()
    with pytest.raises(ValueError, match="--fps"):
        CameraConfig(fps=-1).validate()
