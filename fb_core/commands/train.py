"""`train`: train one FB run, or a population (comma-separated lists), and `train bench`."""

from __future__ import annotations

import dataclasses
import json
import pathlib
import sys

from fb_core import validate
from fb_core.errors import UsageError


def register(sub) -> None:
    p = sub.add_parser(
        "train",
        help="train FB agents in the continuous mazes (one run, or a population from lists); 'train bench' benchmarks",
        description="Train FB runs. Lists (--k 1,10 --seed 0,1,2) give the cross product, trained as populations "
        "(one batched model per group of equal network shapes). Each run gets a folder under --out with config.json, "
        "metrics.jsonl, summary.json, checkpoint.pt, model.pt and replay.pt; an existing checkpoint is resumed. "
        "'train bench [--json]' runs the throughput benchmark instead.",
    )
    p.add_argument("action", nargs="?", choices=["bench"], help="'bench': run the benchmark (fb_core/measure/bench.py)")
    p.add_argument("--env", default="four-rooms", help="maze: four-rooms, maze or large-maze (default four-rooms)")
    p.add_argument("--obs", default="state", help="observations: state (RBF of x, y) or pixels (default state)")
    p.add_argument("--k", default="10", help="action repeats, integers >= 1, comma-separated (default 10)")
    p.add_argument(
        "--gamma",
        default="0.95",
        help="nominal discounts (of the k-repeat MDP) in (0, 1), comma-separated (default 0.95)",
    )
    p.add_argument(
        "--d", default=None, help="embedding dimensions, integers >= 1, comma-separated (default: the profile's)"
    )
    p.add_argument("--steps", default=None, help="gradient steps per run, integer >= 1 (default: the profile's)")
    p.add_argument("--seed", default="0", help="seeds, integers >= 0, comma-separated (default 0)")
    p.add_argument(
        "--profile",
        default="reduced",
        help=(
            "defaults: reduced (2-core CPU budget), extended (the reduced sizes, 15,000 updates a run) "
            "or full (the paper) (default reduced)"
        ),
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="FIELD=VALUE",
        help="override any TrainConfig field, e.g. --set hidden=128 --set lr_f=1e-4 (repeatable)",
    )
    p.add_argument("--device", default="cpu", help="cpu or cuda (default cpu)")
    p.add_argument(
        "--threads", default=None, help="torch CPU threads (default: torch's; 1 is faster on a loaded machine)"
    )
    p.add_argument("--out", default=None, help="output folder (required unless 'bench')")
    p.add_argument("--json", action="store_true", help="print one JSON object per run, one a line (bench: one object)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument(
        "--quick",
        action="store_true",
        help="bench only: reduced sizes, populations of 1 and 2, a few updates (a smoke test)",
    )
    p.add_argument(
        "--populations",
        default=None,
        help="bench only: population sizes G, comma-separated (default 1,8,32,64; --quick: 1,2)",
    )
    p.add_argument(
        "--compiled",
        action="store_true",
        help="bench only: also count the kernel launches of the update under torch.compile (inductor) at "
        "G = 1 for each size, beside eager (compiles C++: about a minute per size on CPU)",
    )
    p.add_argument(
        "--sizes",
        default=None,
        help="bench only: reduced, paper and/or pixels, comma-separated (default reduced,paper; --quick: reduced)",
    )
    p.add_argument(
        "--ceiling",
        default=None,
        metavar="SIZE:G:THREADS,...",
        help="bench only: the settings of the matrix-unit ceiling table (each path's update beside its own "
        "products and convolutions replayed alone in fp32 and bf16; paths fp32 = the default, "
        "bf16 = precision bf16), e.g. reduced:7:1,paper:8:2; sizes reduced, paper, "
        "pixels, tiny (default: reduced:7:1,reduced:14:2,reduced:32:2,paper:8:2,pixels:1:2; --quick: "
        "tiny:2:1; 'none': no table)",
    )
    p.add_argument(
        "--ceiling-only",
        action="store_true",
        help="bench only: the ceiling table alone (not the per-population proxies and the trainer)",
    )
    p.set_defaults(func=train_cmd)


def _ceiling_settings(text) -> tuple:
    """'reduced:7:1,paper:8:2' -> (('reduced', 7, 1), ('paper', 8, 2)); 'none' -> ()."""
    from fb_core.measure.bench import SIZES

    if str(text).strip().lower() == "none":
        return ()
    sizes = [k for k in SIZES if not k.endswith("-tiny")]
    out = []
    for item in str(text).split(","):
        parts = item.strip().split(":")
        if len(parts) != 3:
            raise UsageError(
                f"invalid ceiling {item.strip()!r}: use SIZE:G:THREADS with SIZE one of {', '.join(sizes)}, "
                "e.g. reduced:7:1"
            )
        size = validate.choice("ceiling size", parts[0].strip(), sizes)
        out.append(
            (
                size,
                validate.positive_int("ceiling G", parts[1].strip()),
                validate.positive_int("ceiling threads", parts[2].strip()),
            )
        )
    return tuple(out)


def _seeds(text) -> list[int]:
    return validate.int_list("seed", text, minimum=0)


def _overrides(items: list[str]) -> dict:
    from fb_core.train.config import TrainConfig

    fields = {f.name: f for f in dataclasses.fields(TrainConfig)}
    out = {}
    for item in items:
        if "=" not in item:
            raise UsageError(f"invalid --set {item!r}: use FIELD=VALUE with FIELD one of {', '.join(sorted(fields))}")
        key, value = item.split("=", 1)
        key = key.strip()
        if key not in fields:
            raise UsageError(f"invalid --set field {key!r}: choose from {', '.join(sorted(fields))}")
        default = getattr(TrainConfig(), key)
        try:
            out[key] = (
                type(default)(float(value))
                if isinstance(default, int) and not isinstance(default, bool) and float(value).is_integer()
                else type(default)(value)
            )
        except (TypeError, ValueError):
            raise UsageError(f"invalid --set {key}={value!r}: expected a {type(default).__name__}") from None
    return out


def _creatable_dir(path: pathlib.Path) -> None:
    """Really try to create (and remove) a folder in the nearest existing ancestor: os.access
    says yes to root everywhere, even where nothing can be created (e.g. /proc)."""
    import os
    import tempfile

    probe = pathlib.Path(path).absolute()
    while not probe.exists() and probe.parent != probe:
        probe = probe.parent
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".train-probe-", dir=probe))
    except OSError as exc:
        raise UsageError(
            f"invalid out {str(path)!r}: cannot create folders in {str(probe)!r} ({exc.strerror})"
        ) from None


def _device(text) -> str:
    import torch

    dev = validate.choice("device", text, ["cpu", "cuda"])
    if dev == "cuda" and not torch.cuda.is_available():
        raise UsageError("invalid device 'cuda': no CUDA device is available here; use --device cpu")
    return dev


def build_configs(args) -> list:
    """Validated TrainConfigs of the cross product of the lists (raises UsageError)."""
    from fb_core.train.config import ENVS, OBS_TYPES, PROFILES, make_config

    env = validate.choice("env", args.env, ENVS)
    obs = validate.choice("obs", args.obs, OBS_TYPES)
    profile = validate.choice("profile", args.profile, PROFILES)
    ks = validate.int_list("k", args.k)
    gammas = validate.float_list("gamma", args.gamma, 0.0, 1.0)
    ds = validate.int_list("d", args.d) if args.d is not None else [None]
    steps = validate.positive_int("steps", args.steps) if args.steps is not None else None
    seeds = _seeds(args.seed)
    extra = _overrides(args.set)
    cfgs = []
    for d in ds:
        for k in ks:
            for gamma in gammas:
                for seed in seeds:
                    over = dict(env=env, obs=obs, k=k, gamma=gamma, seed=seed, **extra)
                    if d is not None:
                        over["d"] = d
                    if steps is not None:
                        over["steps"] = steps
                    cfgs.append(make_config(profile, **over))
    return cfgs


def run_name(cfg) -> str:
    return f"{cfg.env}-{cfg.obs}-k{cfg.k}-g{cfg.gamma:g}-d{cfg.d}-s{cfg.seed}"


def train_cmd(args) -> int:
    """`train`: `train bench` measures the update and the trainer (`bench_cmd`), `train` trains the
    runs its lists name, one population per shape (`runs_cmd`)."""
    import torch

    device = _device(args.device)
    if args.threads is not None:
        torch.set_num_threads(validate.positive_int("threads", args.threads))
    return bench_cmd(args, device) if args.action == "bench" else runs_cmd(args, device)


def _bench_options(args) -> dict:
    """The keyword arguments of fb_core.measure.bench.run_bench that the flags ask for."""
    from fb_core.measure.bench import CEILING_SETTINGS, SIZES

    kw = (
        dict(
            populations=(1, 2),
            sizes=("reduced",),
            min_time=0.05,
            trainer_populations=(1,),
            trainer_steps=5,
            ceiling_settings=(("tiny", 2, 1),),
            ceiling_time=0.2,
        )
        if args.quick
        else dict(ceiling_settings=CEILING_SETTINGS)
    )
    if args.populations is not None:
        kw["populations"] = tuple(validate.int_list("populations", args.populations))
    if args.sizes is not None:
        kw["sizes"] = tuple(validate.choice("sizes", x.strip(), SIZES) for x in args.sizes.split(","))
    if args.ceiling is not None:
        kw["ceiling_settings"] = _ceiling_settings(args.ceiling)
    if args.ceiling_only:
        kw.update(populations=(), trainer_populations=())
    return kw


def bench_cmd(args, device: str) -> int:
    """`train bench`: the benchmark's ratios and population speed-ups, as lines or one JSON object."""
    from fb_core.measure.bench import bench_compiled, run_bench

    kw = _bench_options(args)
    log = (lambda *a: None) if args.json else print
    out = run_bench(device=device, log=log, **kw)
    if args.compiled:
        out["compiled"] = [bench_compiled(size, 1, device, log=log) for size in kw.get("sizes", ("reduced", "paper"))]
    if args.json:
        print(json.dumps(out))
        return 0
    for r in out["ratios"]:
        print(
            f"{' / '.join(reversed(list(out['paths'])))}, {r['size']} sizes, G={r['G']}: "
            f"ops {r['ops_per_update']:.2f}x, "
            f"bytes moved {r['bytes_moved_per_update']:.2f}x, bytes allocated {r['bytes_allocated_per_update']:.2f}x, "
            f"agent-updates/s {r['agent_updates_per_s']:.2f}x "
            f"(interleaved medians {r['agent_updates_per_s_interleaved']:.2f}x)"
        )
    for key in [k for k in out if k.startswith("population_speedup") and k != "population_speedup_G"]:
        print(
            f"{key} ({out['population_speedup_G']} agents / 1 agent, {device}, {out['torch_threads']} threads): "
            f"{out[key]:.2f}x"
        )
    return 0


def runs_cmd(args, device: str) -> int:
    """`train --out DIR ...`: the runs of the flags' lists, one population per shape
    (fb_core.train.config.shape_key), each printed as a line or a JSON object."""
    from fb_core.train.api import train_runs
    from fb_core.train.config import shape_key

    if args.out is None:
        raise UsageError("missing --out DIR: the folder that receives the runs")
    cfgs = build_configs(args)
    out = validate.writable_dir("out", args.out)
    _creatable_dir(out)
    names = [run_name(c) for c in cfgs]
    if len(set(names)) != len(names):
        raise UsageError("invalid lists: the same run appears twice (repeated values in --k/--gamma/--d/--seed)")
    groups: dict = {}
    for c, n in zip(cfgs, names):
        groups.setdefault(shape_key(c), []).append((c, n))
    log = lambda *a: print(*a, file=sys.stderr)
    results = {}
    for members in groups.values():
        summaries = train_runs(
            [c for c, _ in members],
            [pathlib.Path(out) / n for _, n in members],
            device=device,
            progress=not args.no_progress,
            log=log,
        )
        for (_, n), s in zip(members, summaries):
            results[n] = s
    for n in names:
        s = results[n]
        if args.json:
            print(json.dumps({"run": n, "dir": str(pathlib.Path(out) / n), **s}))
        else:
            div = f" DIVERGED at step {s['diverged_step']}" if s["diverged"] else ""
            print(
                f"{n}: success {s['success_rate']:.2f} (random {s['random_success_rate']:.2f}), return "
                f"{s['episodic_return']:.2f}, coverage {s['coverage']:.2f}, Bellman {s['bellman_error']:.3g} "
                f"(normalised {s['normalized_bellman_error']:.3g}), stable rank {s['stable_rank']:.2f}{div}"
            )
    return 0
