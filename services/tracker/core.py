"""The tracker's flow routine: a fixed grid of visual tracking windows over the image (§3.1)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roboinfant.config import doc
from roboinfant.tracker.sad import BLOCK, HALF, SEARCH, match_blocks


@dataclass
class TrackerConfig:
    """Tracker service settings."""

    rows: int = doc("rows of tracking windows", 7)
    cols: int = doc("columns of tracking windows", 7)
    margin: int = doc("pixels between the image edge and the outermost search area", 8)
    min_texture: float = doc("minimum grey-level std of a reference block to be valid", 4.0)
    uniqueness: float = doc("second-best SAD must exceed best * (1 + this) + 32", 0.15)

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if not (1 <= self.rows <= 64 and 1 <= self.cols <= 64):
            raise ValueError("--rows and --cols must be in 1..64")
        if self.margin < 0:
            raise ValueError("--margin must be >= 0")


def grid(cfg: TrackerConfig, height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Top-left corners (ys, xs) of the rows x cols reference blocks, row-major."""
    lo = HALF + cfg.margin
    ys = np.linspace(lo, height - (BLOCK + SEARCH - HALF - 1) - cfg.margin, cfg.rows)
    xs = np.linspace(lo, width - (BLOCK + SEARCH - HALF - 1) - cfg.margin, cfg.cols)
    yy, xx = np.meshgrid(np.round(ys).astype(np.int64), np.round(xs).astype(np.int64),
                         indexing="ij")
    return yy.ravel(), xx.ravel()


@dataclass(frozen=True)
class Flow:
    """One flow field: per window (dx, dy), min SAD, validity, centre (rows x cols)."""

    vectors: np.ndarray
    sad: np.ndarray
    valid: np.ndarray
    centers: np.ndarray


def block_texture(img: np.ndarray, ys: np.ndarray, xs: np.ndarray) -> np.ndarray:
    """Grey-level standard deviation of each 8x8 block."""
    idx_y = ys[:, None, None] + np.arange(BLOCK)[None, :, None]
    idx_x = xs[:, None, None] + np.arange(BLOCK)[None, None, :]
    return img[idx_y, idx_x].reshape(len(ys), -1).astype(np.float32).std(axis=1)


def compute_flow(cfg: TrackerConfig, prev: np.ndarray, cur: np.ndarray) -> Flow:
    """The optical flow of the floor between two frames on the window grid (a pmvf sample)."""
    h, w = cur.shape
    ys, xs = grid(cfg, h, w)
    dy, dx, best, second = match_blocks(prev, cur, ys, xs)
    texture = block_texture(prev, ys, xs)
    unique = second > best * (1.0 + cfg.uniqueness) + 32
    inside = (dy > -HALF) & (dy < SEARCH - HALF - 1) & (dx > -HALF) & (dx < SEARCH - HALF - 1)
    valid = (texture >= cfg.min_texture) & unique & inside
    shape = (cfg.rows, cfg.cols)
    centers = np.stack([xs + BLOCK / 2 - 0.5, ys + BLOCK / 2 - 0.5], axis=-1)
    return Flow(vectors=np.stack([dx, dy], axis=-1).astype(np.float32).reshape(*shape, 2),
                sad=best.astype(np.int32).reshape(shape), valid=valid.reshape(shape),
                centers=centers.astype(np.float32).reshape(*shape, 2))


def empty_flow(cfg: TrackerConfig, height: int, width: int) -> Flow:
    """A flow field with every window invalid (first frame of an episode)."""
    ys, xs = grid(cfg, height, width)
    shape = (cfg.rows, cfg.cols)
    centers = np.stack([xs + BLOCK / 2 - 0.5, ys + BLOCK / 2 - 0.5], axis=-1)
    return Flow(vectors=np.zeros((*shape, 2), np.float32), sad=np.zeros(shape, np.int32),
                valid=np.zeros(shape, bool), centers=centers.astype(np.float32).reshape(*shape, 2))


@dataclass
class FlowTracker:
    """Keeps the previous frame and turns each new frame into a flow field."""

    cfg: TrackerConfig
    prev: np.ndarray | None = None
    episode: int = -1
    frame_seq: int = -2

    def update(self, image: np.ndarray, episode: int, frame_seq: int | None = None) -> Flow:
        """Flow from the previous frame to ``image`` if it is the frame just before it (same
        episode, consecutive ``frame_seq``); otherwise an all-invalid field."""
        h, w = image.shape
        same = (self.prev is not None and self.prev.shape == image.shape
                and episode == self.episode
                and (frame_seq is None or frame_seq == self.frame_seq + 1))
        flow = compute_flow(self.cfg, self.prev, image) if same else empty_flow(self.cfg, h, w)
        self.prev, self.episode = image, episode
        self.frame_seq = frame_seq if frame_seq is not None else self.frame_seq + 1
        return flow
