"""Batched pixel observations against OGBench's MuJoCo render (few frames: MuJoCo renders
slowly on a CPU)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from fb_core.envs import PixelRenderer, PointMaze
from fb_core.maps import MAP_NAMES

pytest.importorskip("ogbench")
from fb_core.envs.ogbench_backend import render_ogbench  # noqa: E402
from fb_core.envs.pixels import load_background, render_background  # noqa: E402

FRAMES = 6  # per map


def test_shape_dtype_and_batching():
    r = PixelRenderer("maze", size=64)
    env = PointMaze("maze", num_envs=300, seed=0)
    frames = r.render(env.pos)
    assert frames.shape == (300, 64, 64, 3) and frames.dtype == torch.uint8
    assert torch.equal(r.render(env.pos[:1])[0], frames[0])  # a frame does not depend on the batch
    moved = (frames.int() - r.background.int()).abs().sum(-1) > 0  # (N, 64, 64)
    assert (moved.sum(dim=(1, 2)) >= 3).all()  # every ball is drawn


def test_the_stored_32_pixel_background_is_ogbenchs_render():
    """Four-Rooms at 32 x 32 (issue 41's image pilots and study) reads a stored background, like
    the 64 x 64 ones, instead of starting MuJoCo in every run: it is OGBench's own render."""
    from fb_core.envs.pixels import background_path

    assert background_path("four-rooms", 32).is_file()
    assert np.array_equal(load_background("four-rooms", 32), render_background("four-rooms", 32))


@pytest.mark.parametrize("map_name", MAP_NAMES)
def test_batched_render_matches_ogbench(map_name):
    """Bounds, and why. The background is OGBench's own render (checked exactly), so the two
    frames differ only around the ball, which covers 4 to 12 of the 4096 pixels. (1) Mean
    absolute difference over a frame (uint8 levels, all channels): a ball wrong by 100 levels
    on all of 12 pixels would give 12 * 100 / 4096 = 0.29, so we require <= 0.3, and at most
    0.6 times the difference with no ball drawn at all (the ball is really there and in the
    right place). (2) On the pixels that either render changes, the mean difference must stay
    below 0.6 times that of the empty background (measured: about 0.45). (3) The ball's
    centroid agrees within 1 pixel."""
    env = PointMaze(map_name, num_envs=FRAMES, seed=3)
    xy = env.pos
    ours = PixelRenderer(map_name).render(xy).numpy().astype(np.int64)
    ref = render_ogbench(map_name, xy.double().numpy()).astype(np.int64)
    bg = render_background(map_name).astype(np.int64)
    assert np.array_equal(load_background(map_name), bg)  # the stored asset is OGBench's render
    mad = np.abs(ours - ref).mean()
    mad_empty = np.abs(bg[None] - ref).mean()
    assert mad <= 0.3 and mad <= 0.6 * mad_empty, (mad, mad_empty)
    changed = (np.abs(ref - bg).sum(-1) > 0) | (np.abs(ours - bg).sum(-1) > 0)  # (F, 64, 64)
    patch = np.abs(ours - ref).sum(-1)[changed].mean() / 3
    patch_empty = np.abs(bg[None] - ref).sum(-1)[changed].mean() / 3
    assert patch <= 0.6 * patch_empty, (patch, patch_empty)

    def centroid(frames):
        w = np.abs(frames - bg).sum(-1).astype(float)  # (F, 64, 64)
        r, c = np.mgrid[:64, :64]
        s = w.sum(axis=(1, 2))
        return np.stack([(w * r).sum(axis=(1, 2)) / s, (w * c).sum(axis=(1, 2)) / s], axis=1)

    assert np.abs(centroid(ours) - centroid(ref)).max() <= 1.0
