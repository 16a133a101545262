"""`spectra` and `mdp export`: the exact SR spectrum of a discrete maze, and its MDP as .npz."""

from __future__ import annotations

import io
import json

import numpy as np

from fb_core import validate
from fb_core.discrete.gridworld import DEFAULT_RESOLUTION, DEFAULT_SLIP
from fb_core.maps import MAP_NAMES


def _mdp_args(p):
    p.add_argument("--env", default="four-rooms", help=f"maze map, one of {', '.join(MAP_NAMES)} (default four-rooms)")
    p.add_argument(
        "--resolution",
        default=DEFAULT_RESOLUTION,
        help=f"grid cells per maze cell, integer >= 1 (default {DEFAULT_RESOLUTION})",
    )
    p.add_argument(
        "--slip",
        default=DEFAULT_SLIP,
        help=f"probability that a uniformly random action replaces the chosen one, in [0, 1] (default {DEFAULT_SLIP})",
    )


def register(sub) -> None:
    p = sub.add_parser(
        "spectra",
        help="singular values, stable rank and entropy of the exact SR of a discrete maze",
        description="Spectrum of M = (I - gamma P~^pi)^-1 for the uniform policy in the k-repeat MDP. "
        "gamma is the nominal discount (of the k-repeat MDP); the output also gives gamma_eff = gamma^(1/k).",
    )
    _mdp_args(p)
    p.add_argument("--k", default=1, help="action repeats, integer >= 1 (default 1)")
    p.add_argument("--gamma", default=0.95, help="nominal discount of the k-repeat MDP, in (0, 1) (default 0.95)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=spectra_cmd)

    mdp = sub.add_parser("mdp", help="discrete MDP utilities")
    msub = mdp.add_subparsers(dest="mdp_command", required=True, metavar="SUBCOMMAND")
    e = msub.add_parser("export", help="write P (A, S, S), pi (S, A) and cells (S, 2) to an .npz file")
    _mdp_args(e)
    e.add_argument("--out", required=True, help="output .npz path")
    e.set_defaults(func=export_cmd)


def _validated_mdp_args(args):
    env = validate.choice("env", args.env, MAP_NAMES)
    resolution = validate.positive_int("resolution", args.resolution)
    slip = validate.probability(args.slip, "slip")
    return env, resolution, slip


def spectra_cmd(args) -> int:
    from fb_core.discrete.analysis import sr_spectrum

    env, resolution, slip = _validated_mdp_args(args)
    k = validate.positive_int("k", args.k)
    gamma = validate.discount(args.gamma)
    row = sr_spectrum(env, k, gamma, resolution, slip)
    if args.json:
        print(json.dumps(row.as_json()))
        return 0
    s = row.singular_values
    print(
        f"exact SR of {env} (resolution {resolution}, slip {slip}): "
        f"{row.num_states} states x {row.num_actions} actions, uniform policy"
    )
    print(
        f"k = {k}, nominal gamma = {gamma} (discount of the k-repeat MDP), "
        f"gamma_eff = gamma^(1/k) = {row.gamma_eff:.6f}, effective horizon = {row.horizon_eff:.1f} base steps"
    )
    print(f"stable rank = {row.stable_rank:.4f}   normalised spectral entropy = {row.nse:.4f}")
    print(f"singular values ({s.size}): " + ", ".join(f"{v:.4g}" for v in s[:10]) + (", ..." if s.size > 10 else ""))
    return 0


def export_cmd(args) -> int:
    from fb_core.discrete.gridworld import make_grid_mdp, uniform_policy
    from fb_core.io import atomic_write_bytes

    env, resolution, slip = _validated_mdp_args(args)
    out = validate.writable_file("out", args.out)
    mdp = make_grid_mdp(env, resolution, slip)
    buf = io.BytesIO()
    np.savez(
        buf,
        P=mdp.P,
        pi=uniform_policy(mdp),
        cells=mdp.cells,
        grid_shape=np.array(mdp.grid_shape),
        resolution=np.array(resolution),
        slip=np.array(slip),
        env=np.array(env),
    )
    atomic_write_bytes(out, buf.getvalue())
    print(f"wrote {out}: P {mdp.P.shape}, pi {(mdp.num_states, mdp.num_actions)}, cells {mdp.cells.shape}")
    return 0
