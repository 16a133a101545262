"""Figures of the continuous mazes: fig:environments (the three maps, with sample start/goal
pairs), one map alone (``cli.py env show``), and trajectories of the two backends overlaid."""

from __future__ import annotations

import numpy as np

from fb_core.plots import style

WALL = "#8c8c8c"
FLOOR = "#f4f1ea"


def draw_map(ax, map_name: str, *, title: str | None = None) -> None:
    """Walls of a map in world coordinates (x, y), cell (i, j) centred at (4 j - 4, 4 i - 4)."""
    from matplotlib.patches import Rectangle

    from fb_core.maps import maze_map

    grid = maze_map(map_name)
    rows, cols = grid.shape
    ax.add_patch(Rectangle((-6, -6), 4 * cols, 4 * rows, color=FLOOR, zorder=0))
    for i, j in np.argwhere(grid == 1):
        ax.add_patch(Rectangle((4 * j - 6, 4 * i - 6), 4, 4, color=WALL, lw=0, zorder=1))
    ax.set_xlim(-6, 4 * cols - 6)
    ax.set_ylim(-6, 4 * rows - 6)
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for side in ("top", "right", "left", "bottom"):
        ax.spines[side].set_visible(False)
    ax.set_title(title if title is not None else f"{map_name} ({rows} x {cols})")


def _pairs(ax, starts, goals) -> None:
    starts, goals = np.asarray(starts), np.asarray(goals)
    for (sx, sy), (gx, gy) in zip(starts, goals):
        ax.plot([sx, gx], [sy, gy], color="#4a6fa5", lw=0.5, alpha=0.5, zorder=2)
    ax.scatter(starts[:, 0], starts[:, 1], s=10, color="#2b8a3e", zorder=3, label="start")
    ax.scatter(goals[:, 0], goals[:, 1], s=14, marker="*", color="#c92a2a", zorder=3, label="goal")


def environments(map_names, tasks: dict | None = None):
    """fig:environments: one panel per map; ``tasks[name] = (starts (n, 2), goals (n, 2))``
    adds sample start/goal pairs (lines join each pair)."""
    from fb_core.maps import maze_map

    cols = [maze_map(name).shape[1] for name in map_names]
    fig, axes = style.figure(
        1, len(map_names), width=style.PAGE_WIDTH / len(map_names), height=3.4, gridspec_kw={"width_ratios": cols}
    )
    for ax, name in zip(axes[0], map_names):
        draw_map(ax, name)
        if tasks and name in tasks:
            _pairs(ax, *tasks[name])
    if tasks:  # one legend under the panels, clear of every maze
        fig.legend(*axes[0][-1].get_legend_handles_labels(), loc="lower center", ncol=2, frameon=False)
        fig.tight_layout(rect=(0, 0.07, 1, 1))
    else:
        fig.tight_layout()
    return fig


def map_figure(map_name: str):
    """One map alone (``cli.py env show``)."""
    fig, axes = style.figure(1, 1, width=4.0, height=4.0)
    draw_map(axes[0][0], map_name)
    fig.tight_layout()
    return fig


def backend_trajectories(map_name: str, trajectories: dict):
    """Trajectories (T, 2) of several backends from one start, overlaid on the map
    (``trajectories = {'torch': ..., 'ogbench': ...}``)."""
    fig, axes = style.figure(1, 1, width=5.5, height=5.5)
    ax = axes[0][0]
    draw_map(ax, map_name, title=f"{map_name}: same actions, two backends")
    styles = [dict(color="#1c7ed6", lw=1.6), dict(color="#e8590c", lw=0.8, ls="--")]
    for (label, traj), st in zip(trajectories.items(), styles * len(trajectories)):
        traj = np.asarray(traj)
        ax.plot(traj[:, 0], traj[:, 1], label=label, zorder=3, **st)
    first = np.asarray(next(iter(trajectories.values())))
    ax.scatter(first[:1, 0], first[:1, 1], s=16, color="k", zorder=4, label="start")
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, 0.0), ncol=3, frameon=False)  # under the maze
    fig.tight_layout()
    return fig


def pixel_frames(rows: dict):
    """Frames side by side: ``rows = {'OGBench (MuJoCo)': (F, H, W, 3) uint8, 'batched': ...}``,
    one row per renderer, one column per position."""
    names = list(rows)
    n = len(next(iter(rows.values())))
    fig, axes = style.figure(len(names), n, width=min(2.0, style.PAGE_WIDTH / n), height=2.1)
    for r, name in enumerate(names):
        for c in range(n):
            ax = axes[r][c]
            ax.imshow(np.asarray(rows[name][c]), interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if c == 0:
                ax.set_ylabel(name)
    fig.tight_layout()
    return fig
