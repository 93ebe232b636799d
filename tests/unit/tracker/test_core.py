import cv2
import numpy as np
import pytest

from roboinfant.messages import msgs
from roboinfant.motor.core import MotorConfig, wheel_velocities
from roboinfant.runtime.testing import FakeNode
from roboinfant.tracker import node as tracker_node
from roboinfant.tracker.core import FlowTracker, TrackerConfig, compute_flow, grid
from roboinfant.tracker.sad import match_blocks
from roboinfant.world_sim.core import World
from roboinfant.world_sim.envs import PRESETS


def _texture(seed=0, shape=(240, 320)):
    rng = np.random.default_rng(seed)
    return cv2.GaussianBlur((rng.random(shape) * 255).astype(np.uint8), (5, 5), 1.2)


@pytest.mark.parametrize("dy,dx", [(0, 0), (3, -2), (-8, 7), (7, -8), (-5, 5), (1, 6)])
def test_integer_shift_is_exact(dy, dx):
    prev = _texture()
    cur = np.roll(prev, (dy, dx), axis=(0, 1))
    ys, xs = grid(TrackerConfig(), *prev.shape)
    gdy, gdx, best, _ = match_blocks(prev, cur, ys, xs)
    assert (gdy == dy).all() and (gdx == dx).all()
    assert (best == 0).all()


@pytest.mark.parametrize("n, shifted", [(3, False), (16, False), (17, True), (37, True),
                                        (0, False), (0, True)])
def test_sad_matches_brute_force(n, shifted):
    """Every window, for few and many windows, with and without search centres moved by
    offsets; n = 0: the blocks whose search areas touch the image's four edges (offsets
    that would leave it are clipped back to them)."""
    rng = np.random.default_rng(n)
    prev = rng.integers(0, 256, (80, 90), dtype=np.uint8)
    cur = rng.integers(0, 256, (80, 90), dtype=np.uint8)
    if n:
        ys, xs = rng.integers(8, 80 - 16, n), rng.integers(8, 90 - 16, n)
        offsets = rng.integers(-4, 5, (n, 2)) if shifted else None
    else:  # the corners and edge middles of the area where a block's search fits
        ys = np.array([8, 8, 80 - 15, 80 - 15, 8, 80 - 15, 40, 40])
        xs = np.array([8, 90 - 15, 8, 90 - 15, 45, 45, 8, 90 - 15])
        n = len(ys)
        offsets = np.array([[-9, -9], [-9, 9], [9, -9], [9, 9], [-20, 0], [20, 0], [0, -20],
                            [0, 20]]) if shifted else None
    dy, dx, best, second = match_blocks(prev, cur, ys, xs, offsets=offsets)
    fy, fx, _, _ = match_blocks(prev, cur, ys, xs, offsets=offsets, subpixel=True)

    def vfit(a, b, c):  # the equiangular fit in float32, as the surface is read
        a, b, c = np.float32(a), np.float32(b), np.float32(c)
        den = np.float32(2) * (max(a, c) - b)
        return float(np.clip((a - c) / den, -0.5, 0.5)) if den > 0 else 0.0

    for w in range(n):
        oy, ox = (0, 0) if offsets is None else (
            int(np.clip(offsets[w, 0], 8 - ys[w], 80 - 15 - ys[w])),
            int(np.clip(offsets[w, 1], 8 - xs[w], 90 - 15 - xs[w])))
        ref = prev[ys[w]:ys[w] + 8, xs[w]:xs[w] + 8].astype(int)
        y0, x0 = ys[w] + oy - 8, xs[w] + ox - 8
        d = np.array([[np.abs(ref - cur[y0 + i:y0 + i + 8, x0 + j:x0 + j + 8].astype(int)).sum()
                       for j in range(16)] for i in range(16)])
        i, j = np.unravel_index(d.argmin(), d.shape)
        assert (dy[w], dx[w], best[w]) == (i - 8 + oy, j - 8 + ox, d.min())
        mask = np.ones_like(d, bool)
        mask[max(i - 1, 0):i + 2, max(j - 1, 0):j + 2] = False
        assert second[w] == d[mask].min()
        sy = vfit(d[i - 1, j], d[i, j], d[i + 1, j]) if 0 < i < 15 else 0.0
        sx = vfit(d[i, j - 1], d[i, j], d[i, j + 1]) if 0 < j < 15 else 0.0
        assert (fy[w], fx[w]) == (dy[w] + sy, dx[w] + sx)


def test_search_area_must_fit():
    img = np.zeros((40, 40), np.uint8)
    with pytest.raises(ValueError, match="leaves the image"):
        match_blocks(img, img, np.array([2]), np.array([10]))


def test_flat_blocks_are_invalid():
    prev = np.full((240, 320), 100, np.uint8)
    flow = compute_flow(TrackerConfig(), prev, prev)
    assert not flow.valid.any()


def _flow_of(action, frames=8):
    world = World(PRESETS["empty"], seed=3)
    tr = FlowTracker(TrackerConfig())
    tr.update(world.render(), 0)
    mc = MotorConfig()
    for _ in range(frames):
        world.step(*wheel_velocities(mc, action))
        flow = tr.update(world.render(), 0)
    return flow


def test_forward_motion_field_shape():
    flow = _flow_of(0)  # both wheels quick forward
    v, ok = flow.vectors, flow.valid
    assert ok.mean() > 0.8
    dy = np.where(ok, v[..., 1], np.nan)
    dx = np.where(ok, v[..., 0], np.nan)
    assert np.nanmean(dy) > 1.0  # the floor streams down the image
    assert np.nanmean(dy[-1]) > np.nanmean(dy[0])  # faster near the bottom (closer floor)
    assert np.nanmean(dx[:, 0]) < 0 < np.nanmean(dx[:, -1])  # expansion from the centre


def test_rotation_field_shape():
    left = _flow_of(4)  # right wheel forward, left backward: turn left (counter-clockwise)
    right = _flow_of(20)
    for flow, sign in ((left, 1), (right, -1)):
        v, ok = flow.vectors, flow.valid
        dx = v[..., 0][ok]
        assert ok.mean() > 0.8
        assert sign * np.mean(dx) > 2.0
        assert np.mean(np.abs(v[..., 1][ok])) < np.mean(np.abs(dx)) / 2


def test_node_publishes_one_flow_per_frame_and_survives_bad_input():
    node = FakeNode("tracker")
    tracker_node.setup(node, TrackerConfig())
    img = _texture()
    for k in range(3):
        node.feed("camera/frame", msgs.Frame(t=k / 30, seq=k, frame_seq=k, episode=0,
                                             image=np.roll(img, k, axis=0)))
    node.feed("camera/frame", b"\x00garbage")
    flows = node.sent["tracker/flow"]
    assert [f.frame_seq for f in flows] == [0, 1, 2]
    assert not flows[0].valid.any()
    assert np.allclose(flows[2].vectors[..., 1][flows[2].valid], 1, atol=0.1)  # sub-pixel
    assert node.rejected["camera/frame"] == 1


def test_a_pointed_frame_selects_its_target_and_every_observation_carries_its_frame():
    """The frame carries the operator's pointing: the tracker reads camera/frame alone, and
    hands each frame's episode and events on with what it saw."""

    from roboinfant.world_sim import envs
    from roboinfant.world_sim.core import World as W

    w = W(envs.load("target"), seed=0)
    w.reset((0, 0, 0), (0.5, 0.0))
    u, v, d, _ = w.target_image()
    node = FakeNode("tracker")
    tracker_node.setup(node, TrackerConfig())
    assert node.subscriptions == {"camera/frame"}
    node.feed("camera/frame", msgs.Frame(
        t=0.0, seq=0, frame_seq=0, episode=3, image=w.render(), pointed=True,
        box=np.array([u - d / 2, v - d / 2, d, d], np.float32)))
    node.feed("camera/frame", msgs.Frame(t=0.1, seq=1, frame_seq=1, episode=3,
                                         image=w.render(), action=12, contact=True,
                                         collision=True))
    first, second = node.sent["tracker/target"]
    assert first.found and first.frame_seq == 0 and first.pointed and first.episode == 3
    assert abs(first.x - u) < 2 and abs(first.y - v) < 2
    assert second.found and not second.pointed and second.contact and second.collision
    assert not first.contact and not first.collision


def test_operator_without_a_box_means_lost_reports():
    node = FakeNode("tracker")
    tracker_node.setup(node, TrackerConfig())
    node.feed("camera/frame", msgs.Frame(t=0.0, seq=0, frame_seq=0, episode=0,
                                         image=_texture(), pointed=True))
    node.feed("camera/frame", msgs.Frame(t=0.0, seq=1, frame_seq=1, episode=1,
                                         image=_texture(), pointed=True,
                                         box=np.ones(3, np.float32)))
    seen = node.sent["tracker/target"]
    assert len(seen) == 2 and not any(s.found for s in seen)
    assert node.rejected == {}  # a box of three numbers is logged, not a rejected message


def test_a_frame_of_an_episode_never_pointed_in_is_reported_unseen_at_once():
    """A tracker started mid-episode never hears that episode's pointing: every frame still
    gets its observation (the behaviours go on, searching), found False."""
    node = FakeNode("tracker")
    tracker_node.setup(node, TrackerConfig())
    for k in range(3):
        node.feed("camera/frame", msgs.Frame(t=0.1 * k, seq=k, frame_seq=40 + k, episode=2,
                                             image=_texture()))
    seen = node.sent["tracker/target"]
    assert [s.frame_seq for s in seen] == [40, 41, 42]
    assert not any(s.found or s.pointed for s in seen) and {s.episode for s in seen} == {2}


def test_compiled_block_texture_equals_numpys_std():
    """The validity threshold reads it, so it must be numpy's float32 std bit for bit."""
    from roboinfant.tracker.sad import block_std
    rng = np.random.default_rng(3)
    for _ in range(20):
        img = rng.integers(0, 256, (60, 70), dtype=np.uint8)
        img[:30] //= np.uint8(rng.integers(1, 60))  # low-texture parts near the threshold too
        ys, xs = rng.integers(0, 52, 40), rng.integers(0, 62, 40)
        blocks = img[ys[:, None, None] + np.arange(8)[None, :, None],
                     xs[:, None, None] + np.arange(8)[None, None, :]]
        want = blocks.reshape(40, -1).astype(np.float32).std(axis=1)
        got = block_std(img, ys, xs)
        assert got.dtype == np.float32 and np.array_equal(got, want)
