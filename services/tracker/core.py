"""The tracker's flow routine: a fixed grid of visual tracking windows over the image (§3.1)."""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from roboinfant.runtime.config import doc
from roboinfant.tracker.sad import BLOCK, HALF, SEARCH, block_std, match_blocks


@dataclass
class TrackerConfig:
    """Tracker service settings."""

    rows: int = doc("rows of tracking windows", 7)
    cols: int = doc("columns of tracking windows", 7)
    margin: int = doc("pixels between the image edge and the outermost search area", 8)
    min_texture: float = doc("minimum grey-level std of a reference block to be valid", 4.0)
    uniqueness: float = doc("second-best SAD must exceed best * (1 + this) + 32", 0.15)
    subpixel: bool = doc("refine each displacement below a pixel (equiangular line fit)", True)
    model: str = doc("babyhood's sensorimotor.npz: detect obstacles by flow difference "
                     "(§4.3(a)) and publish tracker/obstacles; empty: no detection", "")
    obstacle_threshold: float = doc("obstacle detection: flow difference that flags a window, "
                                    "px", 2.0)

    def validate(self) -> None:
        """Raise ValueError naming a bad setting."""
        if not (1 <= self.rows <= 64 and 1 <= self.cols <= 64):
            raise ValueError("--rows and --cols must be in 1..64")
        if self.margin < 0:
            raise ValueError("--margin must be >= 0")


def grid(cfg: TrackerConfig, height: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    """Top-left corners (ys, xs) of the rows x cols reference blocks, row-major (read-only:
    made once per grid and image size)."""
    return _grid(cfg.rows, cfg.cols, cfg.margin, height, width)


@functools.lru_cache(maxsize=32)
def _grid(rows: int, cols: int, margin: int, height: int, width: int
          ) -> tuple[np.ndarray, np.ndarray]:
    lo = HALF + margin
    ys = np.linspace(lo, height - (BLOCK + SEARCH - HALF - 1) - margin, rows)
    xs = np.linspace(lo, width - (BLOCK + SEARCH - HALF - 1) - margin, cols)
    yy, xx = np.meshgrid(np.round(ys).astype(np.int64), np.round(xs).astype(np.int64),
                         indexing="ij")
    yy, xx = yy.ravel(), xx.ravel()
    yy.flags.writeable = xx.flags.writeable = False
    return yy, xx


@dataclass(frozen=True)
class Flow:
    """One flow field: per window (dx, dy), min SAD, validity, centre (rows x cols)."""

    vectors: np.ndarray
    sad: np.ndarray
    valid: np.ndarray
    centers: np.ndarray


def flow_at(cfg: TrackerConfig, prev: np.ndarray, cur: np.ndarray, ys: np.ndarray,
            xs: np.ndarray, offsets: np.ndarray | None = None
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Block matching of the blocks at (ys, xs) of ``prev`` in ``cur``: (dy, dx, best SAD, valid)
    flattened; valid when the block is textured, its match unique and inside the search area.
    With ``offsets`` (n, 2) = (dy, dx), each search area is centred on that prediction."""
    dy, dx, best, second = match_blocks(prev, cur, ys, xs, cfg.subpixel, offsets)
    texture = block_std(prev, ys, xs)
    unique = second > best * (1.0 + cfg.uniqueness) + 32
    ry, rx = (dy, dx) if offsets is None else (dy - np.round(offsets[:, 0]),
                                               dx - np.round(offsets[:, 1]))
    inside = (ry > -HALF) & (ry < SEARCH - HALF - 1) & (rx > -HALF) & (rx < SEARCH - HALF - 1)
    return dy, dx, best, (texture >= cfg.min_texture) & unique & inside


def compute_flow(cfg: TrackerConfig, prev: np.ndarray, cur: np.ndarray,
                 offsets: np.ndarray | None = None) -> Flow:
    """The optical flow of the floor between two frames on the window grid (a pmvf sample);
    with ``offsets`` (windows, 2) = (dy, dx), each search area is centred on that prediction."""
    h, w = cur.shape
    ys, xs = grid(cfg, h, w)
    dy, dx, best, valid = flow_at(cfg, prev, cur, ys, xs, offsets)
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


def subgrid(cfg: TrackerConfig, dense: TrackerConfig, height: int, width: int) -> np.ndarray:
    """Indices of ``cfg``'s windows among ``dense``'s (row-major); ValueError if the dense grid
    does not contain every window of ``cfg``."""
    ys, xs = grid(cfg, height, width)
    dys, dxs = grid(dense, height, width)
    where = {(int(y), int(x)): i for i, (y, x) in enumerate(zip(dys, dxs, strict=True))}
    try:
        return np.array([where[(int(y), int(x))] for y, x in zip(ys, xs, strict=True)])
    except KeyError:
        raise ValueError(f"a {dense.rows}x{dense.cols} grid does not contain the "
                         f"{cfg.rows}x{cfg.cols} flow grid: use (2k-1) rows and columns"
                         ) from None


def take(flow: Flow, idx: np.ndarray, shape: tuple[int, int]) -> Flow:
    """The windows ``idx`` of a flow field, as a field of ``shape``."""
    def pick(a: np.ndarray) -> np.ndarray:
        flat = a.reshape(-1, *a.shape[2:])
        return np.ascontiguousarray(flat[idx]).reshape(*shape, *a.shape[2:])
    return Flow(vectors=pick(flow.vectors), sad=pick(flow.sad), valid=pick(flow.valid),
                centers=pick(flow.centers))


@dataclass
class FlowTracker:
    """Keeps the previous frame and turns each new frame into a flow field. With ``dense``, the
    blocks are matched once on that denser grid (kept in ``last_dense``, for obstacle
    detection) and the flow field is its subset on ``cfg``'s grid, the same numbers."""

    cfg: TrackerConfig
    dense: TrackerConfig | None = None
    prev: np.ndarray | None = None
    episode: int = -1
    frame_seq: int = -2
    last_dense: Flow | None = None
    _idx: np.ndarray | None = None

    def update(self, image: np.ndarray, episode: int, frame_seq: int | None = None) -> Flow:
        """Flow from the previous frame to ``image`` if it is the frame just before it (same
        episode, consecutive ``frame_seq``); otherwise an all-invalid field."""
        h, w = image.shape
        same = (self.prev is not None and self.prev.shape == image.shape
                and episode == self.episode
                and (frame_seq is None or frame_seq == self.frame_seq + 1))
        cfg = self.dense or self.cfg
        flow = compute_flow(cfg, self.prev, image) if same else empty_flow(cfg, h, w)
        if self.dense is not None:
            if self._idx is None:
                self._idx = subgrid(self.cfg, self.dense, h, w)
            self.last_dense = flow
            flow = take(flow, self._idx, (self.cfg.rows, self.cfg.cols))
        self.prev, self.episode = image, episode
        self.frame_seq = frame_seq if frame_seq is not None else self.frame_seq + 1
        return flow
