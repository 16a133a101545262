"""`env show`, `env rollout`, `env bench`: the continuous point mazes from the command line."""

from __future__ import annotations

import io
import json
import math

import numpy as np

from fb_core import validate
from fb_core.errors import UsageError
from fb_core.maps import MAP_NAMES

BACKENDS = ("torch", "ogbench")
FIGURE_FORMATS = ("png", "pdf", "svg")


def register(sub) -> None:
    p = sub.add_parser("env", help="continuous point mazes: draw a map, roll out actions, benchmark the backends")
    esub = p.add_subparsers(dest="env_command", required=True, metavar="SUBCOMMAND")

    s = esub.add_parser("show", help="draw a maze map to an image file")
    s.add_argument("--env", default="four-rooms", help=f"maze, one of {', '.join(MAP_NAMES)} (default four-rooms)")
    s.add_argument("--out", required=True, help=f"output image path ({', '.join(FIGURE_FORMATS)})")
    s.set_defaults(func=show_cmd)

    r = esub.add_parser(
        "rollout",
        help="apply actions from a start position; write the position after every base step",
        description="From position (X, Y), apply the actions of A.npy (shape (T, 2), one per base step, "
        "clipped to [-1, 1]) and write the T positions after each step as a (T, 2) float64 .npy file. "
        "No goal: the rollout never ends early.",
    )
    r.add_argument("--env", default="four-rooms", help=f"maze, one of {', '.join(MAP_NAMES)} (default four-rooms)")
    r.add_argument("--backend", default="torch", help=f"one of {', '.join(BACKENDS)} (default torch)")
    r.add_argument("--start", required=True, help="start position X,Y (in a free cell)")
    r.add_argument("--actions", required=True, help="input .npy file of shape (T, 2)")
    r.add_argument("--out", required=True, help="output .npy file, shape (T, 2)")
    r.set_defaults(func=rollout_cmd)

    b = esub.add_parser("bench", help="base steps/s of the batched backend (N = 1, 256, 4096) and of one OGBench env")
    b.add_argument("--env", default="maze", help=f"maze, one of {', '.join(MAP_NAMES)} (default maze)")
    b.add_argument("--seconds", default=1.0, help="seconds of timing per measurement, in (0, 600) (default 1)")
    b.add_argument("--device", default="cpu", help="torch device of the batched backend (default cpu)")
    b.add_argument("--json", action="store_true", help="print one JSON object (with speedup_vs_ogbench)")
    b.set_defaults(func=bench_cmd)


def parse_start(text) -> tuple[float, float]:
    parts = str(text).split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        xy = tuple(float(p) for p in parts)
        if not all(math.isfinite(v) for v in xy):
            raise ValueError
    except ValueError:
        raise UsageError(f"invalid start {text!r}: give two numbers X,Y, for example 0,0") from None
    return xy


def load_actions(path) -> np.ndarray:
    try:
        a = np.load(path, allow_pickle=False)
    except FileNotFoundError:
        raise UsageError(f"invalid actions {str(path)!r}: no such file") from None
    except (ValueError, OSError) as exc:
        raise UsageError(f"invalid actions {str(path)!r}: not a numeric .npy file ({exc})") from None
    if not isinstance(a, np.ndarray) or a.ndim != 2 or a.shape[1] != 2 or a.shape[0] < 1:
        raise UsageError(
            f"invalid actions {str(path)!r}: shape {getattr(a, 'shape', None)}, expected (T, 2) with T >= 1"
        )
    if not np.issubdtype(a.dtype, np.number) or not np.isfinite(a).all():
        raise UsageError(f"invalid actions {str(path)!r}: must be finite numbers")
    return a.astype(np.float64)


def show_cmd(args) -> int:
    from fb_core.io import atomic_write_bytes

    env = validate.choice("env", args.env, MAP_NAMES)
    out = validate.writable_file("out", args.out)
    fmt = out.suffix.lstrip(".").lower()
    if fmt not in FIGURE_FORMATS:
        raise UsageError(
            f"invalid out {str(out)!r}: the suffix must be one of {', '.join('.' + f for f in FIGURE_FORMATS)}"
        )
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from fb_core.plots.envs import map_figure

    fig = map_figure(env)
    buf = io.BytesIO()
    fig.savefig(buf, format=fmt)
    plt.close(fig)
    atomic_write_bytes(out, buf.getvalue())
    print(f"wrote {out}")
    return 0


def rollout(env_name: str, backend: str, start, actions: np.ndarray) -> np.ndarray:
    """Positions (T, 2) float64 after each of the T actions, from ``start``, no goal."""
    import torch

    from fb_core.envs.pointmaze import PointMaze

    far = torch.tensor([[1e6, 1e6]], dtype=torch.float64)
    kw = dict(num_envs=1, dtype=torch.float64, max_steps=10**12, auto_reset=False)
    if backend == "torch":
        env = PointMaze(env_name, **kw)
    else:
        from fb_core.envs.ogbench_backend import OGBenchPointMaze

        env = OGBenchPointMaze(env_name, **kw)
    env.reset_to(torch.tensor([start], dtype=torch.float64), far)
    a = torch.as_tensor(actions, dtype=torch.float64)
    out = np.zeros((len(a), 2))
    for t in range(len(a)):
        out[t] = env.step(a[t : t + 1]).final_obs[0].numpy()
    return out


def rollout_cmd(args) -> int:
    import torch

    from fb_core.envs.pointmaze import PointMaze
    from fb_core.io import atomic_write_bytes

    env = validate.choice("env", args.env, MAP_NAMES)
    backend = validate.choice("backend", args.backend, BACKENDS)
    start = parse_start(args.start)
    if PointMaze(env, num_envs=1).in_wall(torch.tensor([start])).item():
        raise UsageError(f"invalid start {args.start!r}: inside a wall (or outside) of {env!r}")
    validate.readable_file("actions", args.actions)
    out = validate.writable_file("out", args.out)
    actions = load_actions(args.actions)
    if out.suffix != ".npy":
        raise UsageError(f"invalid out {str(out)!r}: must end in .npy")
    traj = rollout(env, backend, start, actions)
    buf = io.BytesIO()
    np.save(buf, traj, allow_pickle=False)
    atomic_write_bytes(out, buf.getvalue())
    print(f"wrote {out}: {len(traj)} positions ({backend} backend, {env})")
    return 0


def bench_cmd(args) -> int:
    import torch

    from fb_core.envs.bench import bench, format_table

    env = validate.choice("env", args.env, MAP_NAMES)
    seconds = validate.float_in("seconds", args.seconds, 0.0, 600.0)
    try:
        device = torch.device(args.device)
    except (RuntimeError, ValueError):
        raise UsageError(f"invalid device {args.device!r}: give cpu, cuda or cuda:N") from None
    if device.type == "cuda" and not torch.cuda.is_available():
        raise UsageError(f"invalid device {args.device!r}: CUDA is not available here (use cpu)")
    if device.type not in ("cpu", "cuda"):
        raise UsageError(f"invalid device {args.device!r}: give cpu, cuda or cuda:N")
    result = bench(env, device=device, min_seconds=seconds)
    print(json.dumps(result) if args.json else format_table(result))
    return 0
