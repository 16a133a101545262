"""Throughput benchmark of the FB update and of the trainer (issue "Speed"), and the
hardware-free proxies of GPU cost (fb_core/measure/proxies.py), for the update's paths side by
side in the same run: 'fp32' (the default) and 'bf16' (`precision='bf16'`: bf16 products on the
matrix units, emulated where a machine has none):

- per update (one gradient step of the whole population, counted once after warm-up): ops
  (non-view aten operations = kernel launches on CUDA), bytes allocated and moved, host
  syncs; and per agent-update (divided by G);
- per training step (one agent step + one update of the trainer): host syncs;
- CPU agent-updates/s of each path;
- with `bench_compiled` (`train bench --compiled`): the update under torch.compile
  (inductor), its kernel launches counted from the profiler (generated kernels + aten ops)
  and its bytes from inductor's own per-graph count, beside the eager update counted the
  same way.

agent-updates/s = G * gradient steps / wall time, for one agent alone and populations of
8 and 32, at the reduced sizes (hidden 64, batch 256, d 50, 121 RBF features) and at the
paper's sizes (hidden 256, batch 512, d 100, 441 RBF features), ensemble 2, on synthetic
batches of RBF features of random arena positions (the update only). Then the whole trainer
step (data collection + update) and one evaluation, timed separately, at the reduced sizes:
where the remaining time goes. `population_speedup` = updates/s of 32 agents / of 1 agent
(reduced sizes, this device). The load average is reported because on a shared machine other
processes distort every number.
"""

from __future__ import annotations

import os
import pathlib
import tempfile
import time

import torch

from fb_core.envs import PointMaze, RBFEncoder
from fb_core.fb.agent import AgentHParams, FBAgent
from fb_core.fb.networks import NetShape
from fb_core.train.options import TrainerOptions
from fb_core.measure.proxies import CostCounter

#: The update's paths: the default (fp32 products) and precision='bf16' (bf16 products on the
#: matrix units, or emulated with the same numbers where there are none).
PATHS = {"fp32": AgentHParams(), "bf16": AgentHParams(precision="bf16")}

SIZES = {
    "reduced": dict(hidden=64, batch=256, d=50, rbf=11),
    "paper": dict(hidden=256, batch=512, d=100, rbf=21),
    "tiny": dict(hidden=16, batch=16, d=8, rbf=5),  # tests
    # image observations at the reduced sizes: 64x64x3, the paper's image batch 128, hidden 64, d 50
    "pixels": dict(hidden=64, batch=128, d=50, pixels=True, pixel_size=64, cnn_channels=32),
    # issue 41's cost table: the image update at 32 x 32 (the encoder's output 32 x 9 x 9 against
    # 32 x 25 x 25) and at the pilot's batch 32, each beside the paper's 64 x 64 and batch 128
    "pixels-32": dict(hidden=64, batch=128, d=50, pixels=True, pixel_size=32, cnn_channels=32),
    "pixels-b32": dict(hidden=64, batch=32, d=50, pixels=True, pixel_size=64, cnn_channels=32),
    "pixels-32-b32": dict(hidden=64, batch=32, d=50, pixels=True, pixel_size=32, cnn_channels=32),
    "pixels-tiny": dict(hidden=16, batch=8, d=8, pixels=True, pixel_size=16, cnn_channels=4),  # tests
}

#: Operations the matrix units do (products and convolutions, forward and backward).
MATMUL_OPS = ("bmm", "baddbmm", "mm", "addmm", "convolution", "convolution_backward")
#: The settings of issue 18's table: (size, G, torch threads); `train bench` measures these.
CEILING_SETTINGS = (("reduced", 7, 1), ("reduced", 14, 2), ("reduced", 32, 2), ("paper", 8, 2), ("pixels", 1, 2))
CEILING_PATHS = ("fp32", "bf16")


def _sync(device):
    if torch.device(device).type == "cuda":
        torch.cuda.synchronize()


def _setup_update(size: str, G: int, device, path: str, compile_mode: str = "off", compile_backend: str = "inductor"):
    """An agent of `path` and a synthetic batch: (agent, (obs, action, next_obs, noise, active))."""
    s = SIZES[size]
    env = PointMaze("four-rooms", num_envs=1, seed=0)
    N = s["batch"]
    gen = torch.Generator().manual_seed(0)
    if s.get("pixels"):  # augmented images as the trainer passes them: float (G, N, H, W, 3) in [0, 255]
        shape = NetShape(
            obs_dim=0,
            d=s["d"],
            hidden=s["hidden"],
            ensemble=2,
            pixels=True,
            pixel_size=s["pixel_size"],
            cnn_channels=s["cnn_channels"],
        )
        img = lambda: (
            torch.randint(0, 256, (G, N, s["pixel_size"], s["pixel_size"], 3), generator=gen).float().to(device)
        )  # noqa: E731
        obs, nxt = img(), img()
    else:
        rbf = RBFEncoder(env.bounds, s["rbf"]).to(device)
        shape = NetShape(obs_dim=rbf.out_dim, d=s["d"], hidden=s["hidden"], ensemble=2)
        lo = torch.tensor([env.bounds[0], env.bounds[2]])
        span = torch.tensor([env.bounds[1] - env.bounds[0], env.bounds[3] - env.bounds[2]])
        xy = lambda: (lo + span * torch.rand(G, N, 2, generator=gen)).to(device)  # noqa: E731
        obs, nxt = rbf(xy()), rbf(xy())
    gens = [torch.Generator().manual_seed(i) for i in range(G)]
    agent = FBAgent(
        shape,
        PATHS[path],
        gens,
        gamma=0.95,
        lr_f=1e-4,
        lr_b=1e-4,
        lr_actor=1e-4,
        divergence_bound=1e9,
        device=device,
        grouped_conv=TrainerOptions().use_grouped_conv(device),
        compile_mode=compile_mode,
        compile_backend=compile_backend,
    )
    action = (torch.rand(G, N, 2, generator=gen) * 2 - 1).to(device)
    nn_, nu = agent.noise_sizes(N)
    noise = agent.split_noise(
        torch.randn(G, nn_, generator=gen).to(device), torch.rand(G, nu, generator=gen).to(device), N
    )
    active = torch.ones(G, dtype=torch.bool, device=device)
    return agent, (obs, action, nxt, noise, active)


def bench_update(
    size: str, G: int, device="cpu", min_time: float = 1.0, max_reps: int = 50, path: str = "fp32", warmup: int = 2
) -> dict:
    """Agent-updates/s and the proxies of one update of G agents at `size` on `path`."""
    agent, (obs, action, nxt, noise, active) = _setup_update(size, G, device, path)
    N = action.shape[1]
    for _ in range(warmup):
        agent.update(obs, action, nxt, noise, active)
    _sync(device)
    with CostCounter() as cost:
        agent.update(obs, action, nxt, noise, active)
    _sync(device)
    reps, t0 = 0, time.perf_counter()
    while reps < 1 or (time.perf_counter() - t0 < min_time and reps < max_reps):
        agent.update(obs, action, nxt, noise, active)
        reps += 1
    _sync(device)
    wall = time.perf_counter() - t0
    return {
        "size": size,
        "G": G,
        "path": path,
        "updates": reps,
        "wall_s": wall,
        "agent_updates_per_s": G * reps / wall,
        "ms_per_agent_update": 1e3 * wall / (G * reps),
        "chunks": len(agent.chunks(N)),
        "ops_per_update": cost.ops,
        "bytes_allocated_per_update": cost.bytes_allocated,
        "bytes_moved_per_update": cost.bytes_moved,
        "syncs_per_update": cost.syncs,
        "bytes_moved_per_agent_update": cost.bytes_moved / G,
        "bytes_allocated_per_agent_update": cost.bytes_allocated / G,
        "ops_per_agent_update": cost.ops / G,
    }


def bench_compiled(
    size: str = "paper", G: int = 1, device="cpu", mode: str = "default", backend: str = "inductor", log=print
) -> dict:
    """Kernel launches per update of the fp32 path compiled with torch.compile (`compile_mode`:
    the FB losses and their backward, the actor's step, Adam) beside the same path eager,
    both counted the same way (`proxies.profiled_launches`: generated
    kernels + aten operations outside them), plus the compile time and agent-updates/s.
    Bytes moved: CostCounter's for the eager paths; for the compiled one, inductor's count of
    each compiled graph's buffer reads and writes (its `inductor_metrics`, per graph, summed
    over the graphs of one update: at G = 1 each runs once) plus the profiler's estimate of
    the aten operations outside the graphs (`profiled_launches`). Agent-updates/s of both
    from interleaved rounds (one update of each per round, medians: a changing machine load
    affects both alike). Slow on CPU: inductor compiles C++ for every graph (about a
    minute at the paper's sizes), so `train bench` runs it only with --compiled."""
    agents = {}

    import logging

    import torch._dynamo
    import torch._inductor.config as inductor_config
    from torch._inductor import compile_fx
    from torch._functorch import config as functorch_config
    from torch._inductor import metrics as inductor_metrics

    from fb_core.measure.proxies import profiled_launches

    out = {"size": size, "G": G, "device": str(device), "mode": mode, "backend": backend}
    for name in ("eager",):
        agent, args = _setup_update(size, G, device, "fp32")
        for _ in range(2):
            agent.update(*args)
        out[f"launches_{name}"] = profiled_launches(lambda: agent.update(*args))
        with CostCounter() as cost:
            agent.update(*args)
        out[f"ops_{name}"] = cost.ops
        out[f"bytes_moved_{name}"] = cost.bytes_moved
        agents[name] = (agent, args)
    torch._dynamo.reset()
    metrics_log = compile_fx.inductor_metrics_log  # INFO on: inductor counts each graph's bytes
    saved = (metrics_log.level, metrics_log.propagate, list(metrics_log.handlers))
    metrics_log.setLevel(logging.INFO)
    metrics_log.propagate, metrics_log.handlers = False, [logging.NullHandler()]
    try:
        # no cached graphs: a cache hit skips the lowering that counts the bytes
        with (
            inductor_config.patch({"cpp.enable_kernel_profile": True, "fx_graph_cache": False}),
            functorch_config.patch(enable_autograd_cache=False),
        ):
            inductor_metrics.reset()
            agent, args = _setup_update(size, G, device, "fp32", compile_mode=mode, compile_backend=backend)
            t0 = time.perf_counter()
            agent.update(*args)
            _sync(device)
            out["compile_s"] = time.perf_counter() - t0
            graphs_bytes = inductor_metrics.num_bytes_accessed
            agent.update(*args)
            out["recompiled"] = inductor_metrics.num_bytes_accessed != graphs_bytes
            mc, _ = agent.update(*args)  # its third update, compared with a fresh eager agent's third
            out["eager_agreement"] = _agreement(mc, agent, *_setup_update(size, G, device, "fp32"), updates=3)
            out["launches_compiled"] = profiled_launches(lambda: agent.update(*args))
    finally:
        metrics_log.setLevel(saved[0])
        metrics_log.propagate, metrics_log.handlers = saved[1], saved[2]
    out["bytes_moved_compiled_graphs"] = graphs_bytes
    out["bytes_moved_compiled"] = graphs_bytes + out["launches_compiled"]["bytes_outside_graphs"]
    agents["compiled"] = (agent, args)
    med, out["throughput_rounds"] = _interleaved_medians(agents, device, min_time=3.0)
    for name, m in med.items():
        out[f"agent_updates_per_s_{name}"] = G / m
    torch._dynamo.reset()
    b = out["launches_eager"]["launches"]
    out["ratio_compiled"] = out["launches_compiled"]["launches"] / b
    out["bytes_ratio_compiled"] = out["bytes_moved_compiled"] / out["bytes_moved_eager"]
    log(
        f"compiled {size} G={G} ({backend}, {mode}): launches per update eager {b}, compiled "
        f"{out['launches_compiled']['launches']} ({out['ratio_compiled']:.2f}x: "
        f"{out['launches_compiled']['generated_kernels']} generated kernels + "
        f"{out['launches_compiled']['aten_ops']} aten ops); "
        f"bytes moved eager {out['bytes_moved_eager'] / 1e6:.1f} MB, "
        f"compiled about {out['bytes_moved_compiled'] / 1e6:.1f} MB "
        f"({out['bytes_ratio_compiled']:.2f}x); compile {out['compile_s']:.0f} s; agent-updates/s (interleaved "
        f"medians) eager {out['agent_updates_per_s_eager']:.1f}, compiled {out['agent_updates_per_s_compiled']:.1f}"
    )
    return out


#: fusion reorders the arithmetic: a compiled update agrees with the eager one within fp32 rounding
AGREE_METRICS = dict(rtol=1e-3, atol=1e-4)
AGREE_PARAMS = dict(rtol=1e-4, atol=1e-5)


def _agreement(metrics, agent, eager, args, updates: int) -> dict:
    """The compiled `agent` after `updates` updates (its last `metrics`) against a fresh eager
    agent of the same seed after as many: the largest differences of the losses and of the
    parameters, and whether each is within fp32 rounding (AGREE_METRICS, AGREE_PARAMS)."""
    for _ in range(updates):
        me, _ = eager.update(*args)

    def worst(a, b, tol):
        a, b = a.detach().double(), b.detach().double()
        return float((a - b).abs().max()), bool(torch.allclose(a, b, **tol))

    m = [worst(metrics[k], me[k], AGREE_METRICS) for k in me]
    p = [worst(agent.model.flat[g], eager.model.flat[g], AGREE_PARAMS) for g in eager.model.flat]
    return {
        "updates": updates,
        "metrics_max_abs_diff": max(x for x, _ in m),
        "metrics_within": all(ok for _, ok in m),
        "params_max_abs_diff": max(x for x, _ in p),
        "params_within": all(ok for _, ok in p),
    }


def _interleaved_medians(agents: dict, device, min_time: float, max_rounds: int = 30) -> tuple[dict, int]:
    """name -> (agent, args): one update of each per round (at least 3 rounds, then until
    min_time or max_rounds), so that a load changing during the run affects all alike.
    Returns (name -> median seconds per update, rounds)."""
    times = {name: [] for name in agents}
    t_end, rounds = time.perf_counter() + min_time, 0
    while rounds < 3 or (time.perf_counter() < t_end and rounds < max_rounds):
        for name, (a, args) in agents.items():
            _sync(device)
            t0 = time.perf_counter()
            a.update(*args)
            _sync(device)
            times[name].append(time.perf_counter() - t0)
        rounds += 1
    return {name: sorted(t)[len(t) // 2] for name, t in times.items()}, rounds


def bench_interleaved(
    size: str, G: int, device="cpu", min_time: float = 1.0, max_rounds: int = 30, paths=("fp32", "bf16")
) -> dict:
    """Throughput ratio paths[1] / paths[0] from alternating updates of the two paths (one each
    per round, after one warm-up each): the median time per update of each path, so a load
    that changes during the run (a shared machine) affects both alike."""
    agents = {p: _setup_update(size, G, device, p) for p in paths}
    for a, args in agents.values():
        a.update(*args)
    med, rounds = _interleaved_medians(agents, device, min_time, max_rounds)
    return {
        "size": size,
        "G": G,
        "rounds": rounds,
        "median_s_per_update": med,
        "agent_updates_per_s": {p: G / m for p, m in med.items()},
        "speedup": med[paths[0]] / med[paths[1]],
    }


def bench_trainer(G: int, device="cpu", steps: int = 60, path: str = "fp32") -> dict:
    """Reduced-size trainer on Four-Rooms, k = 10: ms per agent step in collection, update,
    and one evaluation (50 episodes) of the whole population; host syncs (and ops) of one
    training step (collect + update), counted."""
    from fb_core.train.config import make_config
    from fb_core.train.trainer import PopulationTrainer

    cfgs = [
        make_config("reduced", k=10, seed=i, steps=steps, warmup_steps=20, precision=PATHS[path].precision)
        for i in range(G)
    ]
    with tempfile.TemporaryDirectory() as tmp:
        tr = PopulationTrainer(cfgs, [pathlib.Path(tmp) / str(i) for i in range(G)], device=device, log=lambda *a: None)
        for _ in range(25):
            tr.collect()
        tr.update()
        with CostCounter() as cost:
            tr.collect()
            tr.update()
        t0 = time.perf_counter()
        for _ in range(steps):
            tr.collect()
        t1 = time.perf_counter()
        for _ in range(steps):
            tr.update()
        _sync(device)
        t2 = time.perf_counter()
        tr.evaluate()
        t3 = time.perf_counter()
    return {
        "G": G,
        "path": path,
        "collect_ms_per_step": 1e3 * (t1 - t0) / steps,
        "update_ms_per_step": 1e3 * (t2 - t1) / steps,
        "eval_s": t3 - t2,
        "train_agent_updates_per_s": G * steps / (t2 - t0),
        "syncs_per_training_step": cost.syncs,
        "sync_kinds": dict(cost.sync_names),
        "ops_per_training_step": cost.ops,
    }


def run_bench(
    device="cpu",
    populations=(1, 8, 32, 64),
    sizes=("reduced", "paper"),
    min_time: float = 1.0,
    log=print,
    trainer_populations=(1, 8),
    trainer_steps: int = 60,
    paths=("fp32",),
    warmup: int = 2,
    ceiling_settings=(),
    ceiling_paths=CEILING_PATHS,
    ceiling_time: float = 3.0,
) -> dict:
    """The paths side by side for every size and population; with two paths, `ratios` holds
    paths[1] / paths[0] of every proxy and of the throughput per (size, G). `ceiling_settings` ((size, G, threads),
    ...): `bench_ceiling` of `ceiling_paths` for each, in `ceiling` (`train bench` measures
    CEILING_SETTINGS)."""
    torch.set_flush_denormal(True)
    if not populations and not trainer_populations:  # the ceiling alone
        out = {
            "device": str(device),
            "torch_threads": torch.get_num_threads(),
            "cpu_count": os.cpu_count(),
            "load_average_start": list(os.getloadavg()),
            "update": [],
            "trainer": [],
            "ratios": [],
        }
        out["ceiling"] = _ceilings(ceiling_settings, device, ceiling_paths, ceiling_time, log)
        out["load_average_end"] = list(os.getloadavg())
        return out
    out = {
        "device": str(device),
        "torch_threads": torch.get_num_threads(),
        "cpu_count": os.cpu_count(),
        "load_average_start": list(os.getloadavg()),
        "paths": {p: {"precision": PATHS[p].precision} for p in paths},
        "update": [],
        "trainer": [],
        "ratios": [],
    }
    for size in sizes:
        for G in populations:
            rows = {}
            for path in paths:  # interleaved: the same machine load for both paths
                r = bench_update(size, G, device, min_time, path=path, warmup=warmup)
                log(
                    f"update {size:7s} G={G:3d} {path:8s}: {r['agent_updates_per_s']:8.1f} agent-updates/s, "
                    f"{r['ops_per_update']:5d} ops, {r['bytes_moved_per_agent_update'] / 1e6:8.1f} MB moved and "
                    f"{r['bytes_allocated_per_agent_update'] / 1e6:8.1f} MB allocated per agent-update, "
                    f"{r['syncs_per_update']} syncs"
                )
                out["update"].append(r)
                rows[path] = r
            if len(paths) == 2:
                b, n = rows[paths[0]], rows[paths[1]]
                ab = bench_interleaved(size, G, device, min_time, paths=paths)
                log(
                    f"interleaved {size:7s} G={G:3d}: {paths[1]} / {paths[0]} throughput {ab['speedup']:.2f}x "
                    f"({ab['rounds']} rounds, medians)"
                )
                out["ratios"].append(
                    {
                        "size": size,
                        "G": G,
                        **{
                            k: n[k] / b[k]
                            for k in (
                                "ops_per_update",
                                "bytes_moved_per_update",
                                "bytes_allocated_per_update",
                                "agent_updates_per_s",
                            )
                        },
                        "agent_updates_per_s_interleaved": ab["speedup"],
                    }
                )
    for G in trainer_populations:
        for path in paths:
            r = bench_trainer(G, device, trainer_steps, path=path)
            log(
                f"trainer reduced G={G} {path:8s}: collect {r['collect_ms_per_step']:.1f} ms/step, "
                f"update {r['update_ms_per_step']:.1f} ms/step, "
                f"eval {r['eval_s']:.1f} s, {r['train_agent_updates_per_s']:.1f} agent-updates/s, "
                f"{r['syncs_per_training_step']} host syncs per training step"
            )
            out["trainer"].append(r)
    by = {(r["size"], r["G"]): r["agent_updates_per_s"] for r in out["update"] if r["path"] == paths[-1]}
    gmax = max(populations)
    for size in sizes:
        if (size, 1) in by and (size, gmax) in by:
            key = "population_speedup" if size == "reduced" else f"population_speedup_{size}"
            out[key] = by[(size, gmax)] / by[(size, 1)]
    out["population_speedup_G"] = gmax
    out["paper_updates_per_s_2080ti"] = 1e6 / (12 * 3600)
    out["ceiling"] = _ceilings(ceiling_settings, device, ceiling_paths, ceiling_time, log)
    out["load_average_end"] = list(os.getloadavg())
    return out


def _ceilings(settings, device, paths, min_time, log) -> list:
    res = []
    for size, G, threads in settings:
        r = bench_ceiling(size, G, threads, device, paths, min_time=min_time)
        format_ceiling(r, log)
        res.append(r)
    return res


# ------------------------------------------------------------------ the matrix units' ceiling


def _op_flops(name: str, args: list, out) -> float:
    """FLOPs (2 per multiply-add) of a recorded product or convolution."""
    if name in ("bmm", "baddbmm", "mm", "addmm"):
        a, b = (args[0], args[1]) if name in ("bmm", "mm") else (args[1], args[2])
        M, K = a.shape[-2], a.shape[-1]
        batch = a.shape[0] if a.dim() == 3 else 1
        return 2.0 * batch * M * K * b.shape[-1]
    if name == "convolution":  # (input, weight, bias, stride, padding, dilation, transposed, output_padding, groups)
        w = args[1]  # (c_out, c_in / groups, k, k)
        return 2.0 * out.numel() * w.shape[1] * w.shape[2] * w.shape[3]
    if name == "convolution_backward":  # (grad_out, input, weight, ..., output_mask): grad input + grad weight
        g, w, mask = args[0], args[2], args[-1]
        per = 2.0 * g.numel() * w.shape[1] * w.shape[2] * w.shape[3]
        return per * (int(bool(mask[0])) + int(bool(mask[1])))
    return 0.0


class _MatmulRecorder:
    """Records the products and convolutions of one update (tensor shapes, strides, dtypes and
    the other arguments) through a TorchDispatchMode (forward and backward alike)."""

    def __init__(self):
        from torch.utils._python_dispatch import TorchDispatchMode

        rec = self

        class Mode(TorchDispatchMode):
            def __torch_dispatch__(self, func, types, args=(), kwargs=None):
                out = func(*args, **(kwargs or {}))
                name = func.__name__.split(".")[0]
                if name in MATMUL_OPS and not kwargs:
                    rec.calls.append(
                        (
                            func,
                            [(tuple(a.shape), a.stride(), a.dtype) if isinstance(a, torch.Tensor) else a for a in args],
                            _op_flops(name, list(args), out),
                        )
                    )
                return out

        self.calls: list = []
        self.mode = Mode()

    def __enter__(self):
        self.mode.__enter__()
        return self

    def __exit__(self, *exc):
        return self.mode.__exit__(*exc)

    @property
    def flops(self) -> float:
        return sum(f for _, _, f in self.calls)


class _Replay:
    """The recorded products again, alone, on fresh tensors of the same shapes and strides, in
    `dtype` (float32 or bfloat16): the time of an update's matrix work without anything else."""

    def __init__(self, calls: list, dtype, device):
        self.items = []
        gen = torch.Generator().manual_seed(0)
        for func, args, _ in calls:
            built = []
            for a in args:
                if isinstance(a, tuple) and len(a) == 3 and isinstance(a[2], torch.dtype):
                    shape, stride, dt = a
                    size = 1 + sum((n - 1) * st for n, st in zip(shape, stride)) if all(shape) else 0
                    base = torch.randn(max(size, 1), generator=gen).to(dtype if dt.is_floating_point else dt)
                    built.append(torch.as_strided(base.to(device), shape, stride))
                else:
                    built.append(a)
            self.items.append((func, built))

    def update(self, *args) -> None:  # the interface of _interleaved_medians
        for func, built in self.items:
            func(*built)


def bench_ceiling(
    size: str, G: int, threads: int, device="cpu", paths=CEILING_PATHS, min_time: float = 3.0, max_rounds: int = 30
) -> dict:
    """Each path's update beside its own products and convolutions replayed alone in fp32 and in
    bf16 (`_Replay`), all in interleaved rounds (medians) with `threads` torch threads. Per path:
    agent-updates/s, the matrix work's GFLOP per update, achieved GFLOP/s (that work / the update's
    time) and the fraction of each ceiling: replay time / update time = achieved GFLOP/s over the
    GFLOP/s of the same products alone. Ceiling agent-updates/s = G / replay time: the rate if
    everything but the matrix work cost nothing."""
    from fb_core.fb.layers import has_bf16_units

    old = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        runners, slow, flops = {}, {}, {}
        for path in paths:
            agent, args = _setup_update(size, G, device, path)
            agent.update(*args)
            with _MatmulRecorder() as rec:
                agent.update(*args)
            flops[path] = rec.flops
            runners[path] = (agent, args)
            runners[f"{path}:mm_fp32"] = (_Replay(rec.calls, torch.float32, device), ())
            slow[f"{path}:mm_bf16"] = (_Replay(rec.calls, torch.bfloat16, device), ())
        units = has_bf16_units(device)
        if units:  # in the rounds; without bf16 units these replays are 20-50x slower: timed apart, 3 times
            runners.update(slow)
        for r, a in runners.values():  # one warm-up each
            r.update(*a)
        med, rounds = _interleaved_medians(runners, device, min_time, max_rounds)
        if not units:
            med.update(_interleaved_medians(slow, device, 0.0, 3)[0])
    finally:
        torch.set_num_threads(old)
    rows = []
    for path in paths:
        t, t32, t16 = med[path], med[f"{path}:mm_fp32"], med[f"{path}:mm_bf16"]
        rows.append(
            {
                "size": size,
                "G": G,
                "threads": threads,
                "path": path,
                "ms_per_update": 1e3 * t,
                "agent_updates_per_s": G / t,
                "matmul_gflop_per_update": flops[path] / 1e9,
                "achieved_gflops": flops[path] / t / 1e9,
                "ceiling_gflops_fp32": flops[path] / t32 / 1e9,
                "ceiling_gflops_bf16": flops[path] / t16 / 1e9,
                "fraction_of_fp32_ceiling": t32 / t,
                "fraction_of_bf16_ceiling": t16 / t,
                "ceiling_agent_updates_per_s_fp32": G / t32,
                "ceiling_agent_updates_per_s_bf16": G / t16,
            }
        )
    return {
        "size": size,
        "G": G,
        "threads": threads,
        "rounds": rounds,
        "bf16_units": units,
        "load_average": list(os.getloadavg()),
        "rows": rows,
    }


def format_ceiling(res: dict, log=print) -> None:
    """One line per path of a `bench_ceiling` result."""
    units = (
        "bf16 matrix units"
        if res["bf16_units"]
        else "NO bf16 matrix units here: the bf16 path is emulated in fp32, "
        "the bf16 ceiling is torch's slow bf16 path, "
        "timed apart from the rounds"
    )
    log(
        f"ceiling {res['size']} G={res['G']} {res['threads']} thread(s) ({res['rounds']} interleaved rounds, medians; "
        f"load {res['load_average'][0]:.1f}; {units}):"
    )
    for r in res["rows"]:
        bf = (
            f"{r['fraction_of_bf16_ceiling']:4.0%} of it, {r['ceiling_agent_updates_per_s_bf16']:7.1f}/s"
            if res["bf16_units"]
            else f"the products alone {r['fraction_of_bf16_ceiling']:.0f}x this update's time"
        )
        log(
            f"  {r['path']:5s} {r['ms_per_update']:8.1f} ms/update {r['agent_updates_per_s']:7.1f} agent-updates/s | "
            f"products {r['matmul_gflop_per_update']:6.2f} GFLOP/update at {r['achieved_gflops']:6.1f} GFLOP/s | "
            f"fp32 ceiling {r['ceiling_gflops_fp32']:6.1f} GFLOP/s ({r['fraction_of_fp32_ceiling']:4.0%} of it, "
            f"{r['ceiling_agent_updates_per_s_fp32']:7.1f}/s) | "
            f"bf16 ceiling {r['ceiling_gflops_bf16']:7.1f} GFLOP/s ({bf})"
        )
