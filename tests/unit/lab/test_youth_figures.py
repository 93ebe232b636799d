"""Youth's figures are drawn into PNG files: Fig. 11 (candidates on a frame), Fig. 12(a) (the
four action categories) and the top views (Figs. 12(b), 13)."""

import numpy as np

from roboinfant.lab import youth_figures
from roboinfant.world_sim import envs, layouts


def png(path: str) -> bool:
    with open(path, "rb") as fh:
        return fh.read(8) == b"\x89PNG\r\n\x1a\n"


def test_each_figure_is_a_png(tmp_path):
    d = youth_figures.ensure_dir(str(tmp_path / "figs"))
    image = np.random.default_rng(0).integers(0, 256, (240, 320), np.uint8)
    f11 = youth_figures.fig11(f"{d}/f11.png", image, np.array([[10, 20, 30, 40.0]]),
                              np.array([[25.0, 40.0]]))
    coeffs = np.random.default_rng(1).normal(size=(25, 2))
    f12 = youth_figures.fig12a(f"{d}/f12a.png", coeffs, np.arange(25) % 4)
    room = layouts.draw(envs.load("youth"), 3)
    path = [(0.0, 0.0), (0.2, 0.05), (0.4, 0.1)]
    tops = youth_figures.top_views(f"{d}/top.png", "a title", [room], {"youth": [path]})
    assert all(png(p) for p in (f11, f12, tops))
