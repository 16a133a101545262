"""Batched 64 x 64 x 3 uint8 top-down images of the point maze with OGBench's look
(``ob_type='pixels'``: floor coloured by position, grey walls, goal hidden).

Everything but the ball is static, so a frame is one background image and a stamped ball:

- the background is OGBench's own MuJoCo render with the ball out of view, rendered once and
  stored in ``fb_core/envs/assets/background_<map>_<size>.npy`` for every map at 64 x 64 and
  for Four-Rooms at 32 x 32, the image pilots' size (``write_background_assets`` regenerates
  them; other sizes are rendered from MuJoCo on first use);
- the ball (radius 0.7, centre 0.7 above the floor) is projected with OGBench's camera
  (straight down, lookat (2 (cols - 3), 2 (rows - 3), 0), distance 5 (cols - 2), fovy 45
  degrees; image up = +y, right = +x) and drawn as a disc, each of 4 x 4 subsamples per pixel
  coloured ``BALL_RGB + BALL_SHADE * cos`` (Lambert shading by the light from above, cos =
  sqrt(1 - rho^2) at relative radius rho), coefficients fitted by least squares to OGBench's
  renders (``fit_ball_colour``), then clipped to [0, 255]. The ball covers 4 to 12 pixels;
  MuJoCo's specular highlight and walls hiding part of the ball are not reproduced.
  ``tests/test_envs_pixels.py`` bounds the difference.

Rendering N frames is a few tensor operations on (N, K, K) windows around the balls: no
MuJoCo, no OpenGL, CPU or CUDA.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import torch

from fb_core.envs.pointmaze import BALL_RADIUS, check_map_name
from fb_core.maps import maze_map

ASSETS = Path(__file__).resolve().parent / "assets"
#: The ball's colour model: BALL_RGB + BALL_SHADE * cos(angle to the light), per channel, fitted
#: by ``fit_ball_colour`` to OGBench's 64 x 64 renders (mujoco 4.0.1, Mesa llvmpipe) at 120
#: random positions over the three maps. The negative rim term is the dark silhouette.
BALL_RGB = (-71.5, -88.7, -123.9)
BALL_SHADE = (368.1, 320.0, 281.1)
#: OGBench's camera field of view (MuJoCo's default fovy, degrees).
FOVY = 45.0
SUPERSAMPLE = 4


def camera(map_name: str) -> tuple[float, float, float]:
    """OGBench's custom camera for a map: (lookat_x, lookat_y, distance)."""
    rows, cols = maze_map(map_name).shape
    return 2.0 * (cols - 3), 2.0 * (rows - 3), 5.0 * (cols - 2)


def background_path(map_name: str, size: int) -> Path:
    return ASSETS / f"background_{map_name}_{size}.npy"


def render_background(map_name: str, size: int = 64) -> np.ndarray:
    """OGBench's render with the ball out of view: (size, size, 3) uint8 (needs MuJoCo + EGL)."""
    from fb_core.envs.ogbench_backend import render_ogbench

    return render_ogbench(map_name, [(-1000.0, -1000.0)], size=size)[0]


def write_background_assets(size: int = 64) -> list[Path]:
    """Regenerate the stored backgrounds of every map from OGBench."""
    from fb_core.io import atomic_write_bytes
    import io

    from fb_core.maps import MAP_NAMES

    out = []
    for name in MAP_NAMES:
        buf = io.BytesIO()
        np.save(buf, render_background(name, size), allow_pickle=False)
        out.append(atomic_write_bytes(background_path(name, size), buf.getvalue()))
    return out


def load_background(map_name: str, size: int = 64) -> np.ndarray:
    path = background_path(map_name, size)
    if path.exists():
        return np.load(path, allow_pickle=False)
    return render_background(map_name, size)


class PixelRenderer:
    """``render(xy)``: positions (N, 2) -> frames (N, size, size, 3) uint8 on ``device``."""

    def __init__(self, map_name: str, size: int = 64, device="cpu", ball_rgb=BALL_RGB, ball_shade=BALL_SHADE):
        self.map_name = check_map_name(map_name)
        self.size = int(size)
        self.device = torch.device(device)
        self.background = torch.as_tensor(load_background(map_name, self.size), device=self.device)  # (S, S, 3) uint8
        self.lookat_x, self.lookat_y, self.distance = camera(map_name)
        self.focal = (self.size / 2) / math.tan(math.radians(FOVY) / 2)  # pixels
        self.ball_rgb = torch.tensor(ball_rgb, dtype=torch.float32, device=self.device)  # (3,) rim colour
        self.ball_shade = torch.tensor(ball_shade, dtype=torch.float32, device=self.device)  # (3,) lit part
        # window side: the largest projected diameter plus a margin
        r_max = self.focal * BALL_RADIUS / (self.distance - 2 * BALL_RADIUS)
        self.window = int(math.ceil(2 * r_max)) + 3
        s = (torch.arange(SUPERSAMPLE, dtype=torch.float32, device=self.device) + 0.5) / SUPERSAMPLE
        self._sub = torch.stack(torch.meshgrid(s, s, indexing="ij"), dim=-1).reshape(-1, 2)  # (S2, 2) (dy, dx)

    def project(self, xy: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Ball centres (N, 2) -> image position (N, 2) (row, col, in pixels, continuous) and
        projected radius (N,) in pixels."""
        depth = self.distance - BALL_RADIUS  # the ball's centre is 0.7 above the floor
        col = self.size / 2 + self.focal * (xy[:, 0] - self.lookat_x) / depth
        row = self.size / 2 - self.focal * (xy[:, 1] - self.lookat_y) / depth
        radius = torch.full_like(col, self.focal * BALL_RADIUS / math.sqrt(depth**2 - BALL_RADIUS**2))
        return torch.stack([row, col], dim=-1), radius

    def render(self, xy, return_terms: bool = False) -> torch.Tensor:
        xy = torch.as_tensor(xy, device=self.device, dtype=torch.float32).reshape(-1, 2)  # (N, 2)
        n, S, K = xy.shape[0], self.size, self.window
        centre, radius = self.project(xy)  # (N, 2), (N,)
        top_left = torch.floor(centre).long() - K // 2  # (N, 2)
        k = torch.arange(K, device=self.device)
        rows = top_left[:, 0, None] + k  # (N, K)
        cols = top_left[:, 1, None] + k  # (N, K)
        # subpixel sample positions (N, K, K, S2) relative to the ball centre
        dy = rows[:, :, None, None].float() + self._sub[:, 0] - centre[:, 0, None, None, None]  # (N, K, 1, S2)
        dx = cols[:, None, :, None].float() + self._sub[:, 1] - centre[:, 1, None, None, None]  # (N, 1, K, S2)
        rho2 = (dy * dy + dx * dx) / radius[:, None, None, None] ** 2  # (N, K, K, S2)
        inside = rho2 <= 1.0
        cover = inside.float().mean(dim=-1)  # (N, K, K)
        # Lambert shading of a sphere lit from above: cos = sqrt(1 - rho^2)
        shade = (torch.sqrt((1.0 - rho2).clamp_min(0)) * inside).mean(dim=-1)  # (N, K, K)
        visible = (rows[:, :, None] >= 0) & (rows[:, :, None] < S) & (cols[:, None, :] >= 0) & (cols[:, None, :] < S)
        cover = cover * visible
        shade = shade * visible
        r_idx = rows.clamp(0, S - 1)[:, :, None].expand(n, K, K)
        c_idx = cols.clamp(0, S - 1)[:, None, :].expand(n, K, K)
        bg = self.background[r_idx, c_idx].float()  # (N, K, K, 3)
        if return_terms:
            return rows, cols, cover, shade, visible
        patch = (
            bg * (1 - cover[..., None]) + cover[..., None] * self.ball_rgb + shade[..., None] * self.ball_shade
        )  # (N, K, K, 3)
        frames = self.background.expand(n, S, S, 3).clone()  # (N, S, S, 3) uint8
        b_idx = torch.arange(n, device=self.device)[:, None, None].expand(n, K, K)
        keep = visible  # off-image window pixels are not written
        frames[b_idx[keep], r_idx[keep], c_idx[keep]] = patch[keep].round().clamp(0, 255).to(torch.uint8)
        return frames


def fit_ball_colour(map_names=None, n: int = 40, seed: int = 5) -> tuple[tuple, tuple]:
    """Least-squares fit of (BALL_RGB, BALL_SHADE) to OGBench's renders at n random positions
    per map: every window pixel is bg (1 - cover) + rgb cover + shade * mean(cos) (needs MuJoCo)."""
    from fb_core.envs.ogbench_backend import render_ogbench
    from fb_core.envs.pointmaze import PointMaze
    from fb_core.maps import MAP_NAMES

    lhs, rhs = [], []
    for name in map_names or MAP_NAMES:
        xy = PointMaze(name, num_envs=n, seed=seed).pos
        r = PixelRenderer(name)
        rows, cols, cover, shade, visible = r.render(xy, return_terms=True)
        ref = torch.as_tensor(render_ogbench(name, xy.double().numpy())).double()
        m, k = rows.shape
        ri = rows.clamp(0, r.size - 1)[:, :, None].expand(m, k, k)
        ci = cols.clamp(0, r.size - 1)[:, None, :].expand(m, k, k)
        bi = torch.arange(m)[:, None, None].expand(m, k, k)
        bg = r.background[ri, ci].double()
        sel = visible & (cover > 0)
        rhs.append((ref[bi, ri, ci] - bg * (1 - cover[..., None].double()))[sel])
        lhs.append(torch.stack([cover, shade], -1).double()[sel])
    coef = torch.linalg.lstsq(torch.cat(lhs), torch.cat(rhs)).solution  # (2, 3)
    return tuple(coef[0].tolist()), tuple(coef[1].tolist())
