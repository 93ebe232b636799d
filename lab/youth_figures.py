"""Figures of the youth stage, like the paper's: Fig. 11 (a frame with the obstacle candidates),
Fig. 12(a) (the four action categories in the (a1, a2) plane), Fig. 12(b) and 13 (top views of
avoidance and of the coordinated behaviour)."""

from __future__ import annotations

import os

import cv2
import numpy as np

from roboinfant.science.actions import label

COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def fig11(path: str, image: np.ndarray, boxes: np.ndarray, flagged_centres: np.ndarray) -> str:
    """A camera frame with its obstacle candidates (boxes) and flagged windows (circles)."""
    vis = cv2.cvtColor(cv2.resize(image, None, fx=2, fy=2, interpolation=cv2.INTER_NEAREST),
                       cv2.COLOR_GRAY2BGR)
    for x, y in flagged_centres:
        cv2.circle(vis, (int(2 * x), int(2 * y)), 7, (0, 0, 255), 2)
    for x, y, w, h in boxes:
        cv2.rectangle(vis, (int(2 * x), int(2 * y)), (int(2 * (x + w)), int(2 * (y + h))),
                      (0, 255, 255), 2)
    cv2.imwrite(path, vis)
    return path


def fig12a(path: str, coeffs: np.ndarray, labels: np.ndarray) -> str:
    """The 25 actions in the (a1, a2) plane, coloured by their category."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(5.5, 5))
    for k in range(int(labels.max()) + 1):
        sel = labels == k
        ax.scatter(coeffs[sel, 0], coeffs[sel, 1], s=30, color=COLOURS[k % 4],
                   label=f"category {k}")
    for i, (a1, a2) in enumerate(coeffs[:, :2]):
        ax.annotate(label(i), (a1, a2), fontsize=7)
    ax.set(xlabel="a1", ylabel="a2", title="Fig. 12(a): four categories of actions")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def top_views(path: str, title: str, rooms: list, runs: dict[str, list],
              held: dict[str, list] | None = None, remembered: list | None = None) -> str:
    """Top views of episodes: each room's obstacles and ball, each run's path in it; where
    ``held`` says avoidance had control, that run's path is drawn thick (the detour); the
    ``remembered`` obstacles (x, y, radius) of each room, as the robot placed them, as rings."""
    plt = _plt()
    n = len(rooms)
    fig, axes = plt.subplots(1, n, figsize=(3.2 * n, 3.4), squeeze=False)
    for ax, i in zip(axes[0], range(n), strict=True):
        room = rooms[i]
        for o in room.obstacles:
            ax.add_patch(plt.Circle((o.x, o.y), o.radius, color="0.4"))
        if room.ball is not None:
            ax.add_patch(plt.Circle(room.ball, 0.06, color="tab:red"))
        if remembered is not None and i < len(remembered):
            for k, (x, y, r) in enumerate(remembered[i]):
                if k % 7 == 0:  # a sample: the memory as it drifted with the robot's odometry
                    ax.add_patch(plt.Circle((x, y), r, fill=False, ls="--", lw=0.6,
                                            color="tab:purple", alpha=0.5))
        for (name, paths), colour in zip(runs.items(), ("tab:blue", "tab:orange", "tab:green"),
                                         strict=False):
            p = np.array(paths[i])
            if len(p):
                ax.plot(p[:, 0], p[:, 1], color=colour, lw=1.2, label=name)
                on = np.array((held or {}).get(name, [[]] * (i + 1))[i], bool)
                if len(on) == len(p) and on.any():
                    seg = np.where(on[:, None], p, np.nan)
                    ax.plot(seg[:, 0], seg[:, 1], color=colour, lw=3.5, alpha=0.6)
        ax.set(aspect="equal", xlim=(-0.3, 1.1), ylim=(-0.7, 0.7), title=f"room {i}")
    axes[0][0].legend(fontsize=7)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def ensure_dir(path: str) -> str:
    """Create a figures directory if needed."""
    os.makedirs(path, exist_ok=True)
    return path
