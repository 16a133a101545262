# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Fig. 3: The environments
# <small>The paper's Fig. 3, the three mazes (LaTeX label <code>fig:environments</code>): no claim rests on it</small>
#
# The continuous tasks are OGBench's point maze. The state is the ball's position $(x, y)$; an
# action $a \in [-1, 1]^2$ moves it by $0.2\,a$, and MuJoCo's soft contact pushes it partly back
# out of the walls it penetrates. Success is reaching within 1.0 of the goal (reward 1, the
# episode ends); the time limit is 1000 base steps. Start and goal are two distinct free cells
# drawn uniformly, each plus uniform noise of $\pm 1$ per axis.
#
# Training needs millions of steps, so the book's batched point maze simulates the same
# dynamics for $N$ environments at once in torch; the real OGBench environment is the
# reference it is checked against, on this page and in the test suite. Maze and Large-Maze
# are OGBench's `medium` and `large` maps;
# Four-Rooms is ours (OGBench has none): a 9 x 9 map whose 7 x 7 interior a plus-shaped wall
# splits into four 3 x 3 rooms, one door in each arm (the same map as the discrete pages).

# %% tags=["parameters"]
profile = "reduced"

# %%
import numpy as np
import torch

from fb_core.envs import CONTACT_RESIDUAL, PointMaze
from fb_core.envs.agreement import agreement_settings, held_random_actions, one_step_agreement, open_loop
from fb_core.maps import MAP_NAMES
from fb_core.booktools import provenance, show_figure, show_table, show_text
from fb_core.plots.envs import backend_trajectories, environments

# the profile's sample sizes (fb_core.envs.agreement.AGREEMENT_SETTINGS)
ag = agreement_settings(profile)
n_states, n_pairs = ag.n_states, ag.n_pairs
show_text(f"profile {profile}: {n_states} one-step checks per map, {n_pairs} start/goal pairs shown")
tasks = {
    name: PointMaze(name, num_envs=1).sample_tasks(n_pairs, torch.Generator().manual_seed(0)) for name in MAP_NAMES
}
task_rows = [
    {
        "map": name,
        "pair": i,
        "start_x": float(st[i, 0]),
        "start_y": float(st[i, 1]),
        "goal_x": float(gl[i, 0]),
        "goal_y": float(gl[i, 1]),
    }
    for name, (st, gl) in tasks.items()
    for i in range(len(st))
]

# %% [markdown]
# ## The mazes

# %%
show_figure(
    environments(MAP_NAMES, tasks),
    task_rows,
    environments,
    name="environments",
    profile=profile,
    interval="one sample of the reset protocol (seed 0): no interval",
)

# %% [markdown]
# ## The dynamics, and how closely the batched model follows MuJoCo
#
# OGBench's step sets the position to $q + 0.2\,a$ and the velocity to 0, then runs five
# MuJoCo steps: the motors are never used, MuJoCo only resolves contacts. For a ball of
# radius 0.7 that penetrates a wall box by $p$ (0.7 minus the distance from its centre to the
# box), one step leaves $c\,p$, with a constant $c$ measured from MuJoCo (below, and
# re-measured in a test). With
# several contacts the batched model takes the smallest push that gives each contact its
# single-contact push along its normal: in a concave corner the per-axis maximum of the two
# pushes, at the seam of two boxes forming a flat wall the face push alone. (The per-axis
# maximum of all pushes, the first rule we tried, snags the ball at such seams and leaves
# MuJoCo's trajectory when sliding along a wall.) One step moves at most $0.2\sqrt{2}$, so only
# the 3 x 3 cells around the ball can touch it.
#
# One step from the same states (half of them within 0.2 of a wall) with the same random
# actions, max-norm error per number of wall boxes touched:

# %%
from fb_core.envs.ogbench_backend import measure_contact_residual

c = measure_contact_residual()
show_text(
    f"contact residual c measured in MuJoCo: {c['c']:.7f} (range over depths {c['c_min']:.7f} .. "
    f"{c['c_max']:.7f}); the torch model uses {CONTACT_RESIDUAL}"
)
show_table(
    [
        {"map": name, "contacts": label, "steps": count, "mean error": mean, "max error": worst}
        for name in MAP_NAMES
        for label, (count, mean, worst) in one_step_agreement(name, n_states, seed=1).items()
    ],
    caption="one step from the same states with the same actions: max-norm distance between the backends",
)

# %% [markdown]
# The table separates free moves, single contacts and multiple contacts: a single contact is
# limited by the accuracy of $c$ and of MuJoCo's solver; at corners and seams MuJoCo solves
# the contacts jointly, with friction, which the batched model leaves out. Over long open-loop rollouts
# these small differences may add up. Here are 1000 base steps of random actions held for 10
# steps each, and a run that slides along walls into corners, from the same start in both
# backends:

# %%
slide = torch.tensor([[1.0, 0.3], [0.2, 1.0], [-1.0, -0.4], [-0.3, 1.0], [1.0, -1.0], [-1.0, 1.0]], dtype=torch.float64)
runs, drift = {}, []
starts = {"four-rooms": (4.0, 4.0), "maze": (0.0, 0.0), "large-maze": (12.0, 8.0)}
for name in MAP_NAMES:
    random_run = open_loop(name, starts[name], held_random_actions(1000, 10, seed=2))
    sliding = open_loop(
        name, starts[name], torch.cat([slide.repeat_interleave(60, 0), held_random_actions(640, 10, seed=3)])
    )
    runs[name] = sliding
    drift.append({"map": name, "random actions": random_run["max_distance"], "wall sliding": sliding["max_distance"]})
show_table(drift, caption="largest distance between the backends over 1000 base steps")

# %%
traj = {"torch (batched)": runs["maze"]["torch"], "OGBench (MuJoCo)": runs["maze"]["ogbench"]}
show_figure(
    backend_trajectories("maze", traj),
    [
        {"backend": b, "step": t, "x": float(p[0]), "y": float(p[1])}
        for b, tr in traj.items()
        for t, p in enumerate(np.asarray(tr))
    ],
    backend_trajectories,
    name="environments_backends",
    profile=profile,
    interval="one rollout: no interval",
)

# %% [markdown]
# ## Pixels
#
# OGBench's pixel observation is a 64 x 64 top-down render: the floor coloured by position,
# grey walls, the goal hidden. Only the ball moves, so the batched renderer keeps OGBench's own
# render of the empty maze as a background and stamps a shaded disc where the camera sees the
# ball, for $N$ positions at once. Top: MuJoCo; bottom: the batched renderer.

# %%
from fb_core.envs import PixelRenderer
from fb_core.envs.ogbench_backend import render_ogbench
from fb_core.plots.envs import pixel_frames

xy = PointMaze("maze", num_envs=4, seed=3).pos
ref = render_ogbench("maze", xy.double().numpy())
ours = PixelRenderer("maze").render(xy).numpy()
show_text(f"mean absolute difference over the frames: {np.abs(ours.astype(int) - ref.astype(int)).mean():.3f} of 255")
show_figure(
    pixel_frames({"OGBench (MuJoCo)": ref, "batched": ours}),
    [
        {
            "frame": i,
            "x": float(p[0]),
            "y": float(p[1]),
            "mean_abs_difference": float(np.abs(ours[i].astype(int) - ref[i].astype(int)).mean()),
        }
        for i, p in enumerate(xy.numpy())
    ],
    pixel_frames,
    name="environments_pixels",
    profile=profile,
    interval="one frame per position: no interval",
)

# %% [markdown]
# ## Speed
#
# `python cli.py env bench` measures base steps per second of
# the batched model at $N$ = 1, 256 and 4096 next to one OGBench environment in the same run.
# It is not run here: timings depend on the machine and its load, so the book reports none.

# %%
provenance("environments", profile)
