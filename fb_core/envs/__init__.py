"""Batched continuous point mazes (OGBench dynamics in torch), action repetition, RBF and
pixel observations, and the real OGBench environment as the reference backend.

``PointMaze``, ``ActionRepeat`` and ``RBFEncoder`` need only torch. ``PixelRenderer`` needs
only torch too. ``make_ogbench_env`` / ``OGBenchPointMaze`` import ogbench and mujoco lazily.
"""

import os

# MuJoCo picks its OpenGL backend when first imported: headless EGL unless the user chose one.
os.environ.setdefault("MUJOCO_GL", "egl")

from fb_core.envs.pointmaze import (  # noqa: E402
    ACTION_SCALE,
    BALL_RADIUS,
    CONTACT_RESIDUAL,
    GOAL_TOL,
    MAX_STEPS,
    ActionRepeat,
    PointMaze,
    StepResult,
    arena_bounds,
    map_extent,
)
from fb_core.envs.rbf import RBFEncoder  # noqa: E402

__all__ = [
    "ACTION_SCALE",
    "BALL_RADIUS",
    "CONTACT_RESIDUAL",
    "GOAL_TOL",
    "MAX_STEPS",
    "ActionRepeat",
    "OGBenchPointMaze",
    "PixelRenderer",
    "PointMaze",
    "RBFEncoder",
    "StepResult",
    "arena_bounds",
    "make_ogbench_env",
    "map_extent",
]


def __getattr__(name):  # lazy: the reference backend imports ogbench + mujoco
    if name in ("OGBenchPointMaze", "make_ogbench_env", "measure_contact_residual"):
        from fb_core.envs import ogbench_backend

        return getattr(ogbench_backend, name)
    if name == "PixelRenderer":
        from fb_core.envs.pixels import PixelRenderer

        return PixelRenderer
    raise AttributeError(f"module 'fb_core.envs' has no attribute {name!r}")
