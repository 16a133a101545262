"""Throughput benchmark of the FB update and of the trainer (issue "Speed"), and the
hardware-free proxies of GPU cost (fb_core/train/proxies.py), for today's code path
('baseline': every TrainerOptions off, sim='host', adam='v1', version-1 FB conventions) and the
new one ('lean': the default options, sim='device', adam='onepass', Meta Motivo's conventions)
side by side in the same run:

- per update (one gradient step of the whole population, counted once after warm-up): ops
  (non-view aten operations = kernel launches on CUDA), bytes allocated and moved, host
  syncs; and per agent-update (divided by G);
- per training step (one agent step + one update of the trainer): host syncs;
- CPU agent-updates/s of both paths;
- with `bench_compiled` (`train bench --compiled`): the lean update under torch.compile
  (inductor), its kernel launches counted from the profiler (generated kernels + aten ops)
  and its bytes from inductor's own per-graph count, beside eager lean and the baseline
  counted the same way.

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
from fb_core.train.proxies import CostCounter

PATHS = {"baseline": TrainerOptions.baseline(), "lean": TrainerOptions()}
SIMS = {"baseline": "host", "lean": "device"}
ADAMS = {"baseline": "v1", "lean": "onepass"}
# FB conventions: today's code before issues 9 and 12 (our version-1 conventions) against the
# defaults (Meta Motivo's), so the baseline is exactly CONFIG_VERSION 1's update; Meta Motivo's
# 'after_f' actor order costs a second pass through F (benchmarks/fb_conventions_speed.py
# measures the conventions alone).
HPARAMS = {"baseline": AgentHParams(fb_target_agg="min", orth_form="controllable_agent", actor_update="joint",
                                    straight_through=False, z_other_state="with_replacement", f_init_gain=1.0,
                                    conv_init_gain=1.0),
           "lean": AgentHParams()}

SIZES = {
    "reduced": dict(hidden=64, batch=256, d=50, rbf=11),
    "paper": dict(hidden=256, batch=512, d=100, rbf=21),
    "tiny": dict(hidden=16, batch=16, d=8, rbf=5),  # tests
}


def _sync(device):
    if torch.device(device).type == "cuda":
        torch.cuda.synchronize()


def _setup_update(size: str, G: int, device, path: str, compile_mode: str = "off", compile_backend: str = "inductor"):
    """An agent of `path` and a synthetic batch: (agent, (obs, action, next_obs, noise, active))."""
    s = SIZES[size]
    opts = PATHS[path]
    env = PointMaze("four-rooms", num_envs=1, seed=0)
    rbf = RBFEncoder(env.bounds, s["rbf"]).to(device)
    shape = NetShape(obs_dim=rbf.out_dim, d=s["d"], hidden=s["hidden"], ensemble=2)
    gens = [torch.Generator().manual_seed(i) for i in range(G)]
    agent = FBAgent(shape, HPARAMS[path], gens, gamma=0.95, lr_f=1e-4, lr_b=1e-4, lr_actor=1e-4,
                    divergence_bound=1e9, device=device, lean_grads=opts.lean_grads, fused_adam=opts.fused_adam,
                    adam=ADAMS[path], compile_mode=compile_mode, compile_backend=compile_backend)
    N = s["batch"]
    gen = torch.Generator().manual_seed(0)
    lo = torch.tensor([env.bounds[0], env.bounds[2]])
    span = torch.tensor([env.bounds[1] - env.bounds[0], env.bounds[3] - env.bounds[2]])
    xy = lambda: (lo + span * torch.rand(G, N, 2, generator=gen)).to(device)  # noqa: E731
    obs, nxt = rbf(xy()), rbf(xy())
    action = (torch.rand(G, N, 2, generator=gen) * 2 - 1).to(device)
    nn_, nu = agent.noise_sizes(N)
    noise = agent.split_noise(torch.randn(G, nn_, generator=gen).to(device), torch.rand(G, nu, generator=gen).to(device), N)
    active = torch.ones(G, dtype=torch.bool, device=device)
    return agent, (obs, action, nxt, noise, active)


def bench_update(size: str, G: int, device="cpu", min_time: float = 1.0, max_reps: int = 50,
                 path: str = "lean", warmup: int = 2) -> dict:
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
    return {"size": size, "G": G, "path": path, "updates": reps, "wall_s": wall, "agent_updates_per_s": G * reps / wall,
            "ms_per_agent_update": 1e3 * wall / (G * reps), "chunks": -(-G // agent.chunk_size(N)),
            "ops_per_update": cost.ops, "bytes_allocated_per_update": cost.bytes_allocated,
            "bytes_moved_per_update": cost.bytes_moved, "syncs_per_update": cost.syncs,
            "bytes_moved_per_agent_update": cost.bytes_moved / G, "bytes_allocated_per_agent_update": cost.bytes_allocated / G,
            "ops_per_agent_update": cost.ops / G}


def bench_compiled(size: str = "paper", G: int = 1, device="cpu", mode: str = "default", backend: str = "inductor",
                   log=print) -> dict:
    """Kernel launches per update of the lean path compiled with torch.compile (`compile_mode`:
    the losses and their backward, the actor's step, the one-pass Adam) beside the same path
    eager and the baseline, all counted the same way (`proxies.profiled_launches`: generated
    kernels + aten operations outside them), plus the compile time and agent-updates/s.
    Bytes moved: CostCounter's for the eager paths; for the compiled one, inductor's count of
    each compiled graph's buffer reads and writes (its `inductor_metrics`, per graph, summed
    over the graphs of one update: at G = 1 each runs once) plus the profiler's estimate of
    the aten operations outside the graphs (`profiled_launches`). Agent-updates/s of the three
    from interleaved rounds (one update of each per round, medians: a changing machine load
    affects all three alike). Slow on CPU: inductor compiles C++ for every graph (about a
    minute at the paper's sizes), so `train bench` runs it only with --compiled."""
    agents = {}

    import logging

    import torch._dynamo
    import torch._inductor.config as inductor_config
    from torch._inductor import compile_fx
    from torch._functorch import config as functorch_config
    from torch._inductor import metrics as inductor_metrics

    from fb_core.train.proxies import profiled_launches

    out = {"size": size, "G": G, "device": str(device), "mode": mode, "backend": backend}
    for name in ("baseline", "lean"):
        agent, args = _setup_update(size, G, device, name)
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
        with inductor_config.patch({"cpp.enable_kernel_profile": True, "fx_graph_cache": False}), \
                functorch_config.patch(enable_autograd_cache=False):
            inductor_metrics.reset()
            agent, args = _setup_update(size, G, device, "lean", compile_mode=mode, compile_backend=backend)
            t0 = time.perf_counter()
            agent.update(*args)
            _sync(device)
            out["compile_s"] = time.perf_counter() - t0
            graphs_bytes = inductor_metrics.num_bytes_accessed
            agent.update(*args)
            out["recompiled"] = inductor_metrics.num_bytes_accessed != graphs_bytes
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
    b = out["launches_baseline"]["launches"]
    out["ratio_compiled"] = out["launches_compiled"]["launches"] / b
    out["ratio_lean"] = out["launches_lean"]["launches"] / b
    out["bytes_ratio_compiled"] = out["bytes_moved_compiled"] / out["bytes_moved_baseline"]
    out["bytes_ratio_lean"] = out["bytes_moved_lean"] / out["bytes_moved_baseline"]
    log(f"compiled {size} G={G} ({backend}, {mode}): launches per update baseline {b}, lean eager "
        f"{out['launches_lean']['launches']} ({out['ratio_lean']:.2f}x), lean compiled "
        f"{out['launches_compiled']['launches']} ({out['ratio_compiled']:.2f}x: "
        f"{out['launches_compiled']['generated_kernels']} generated kernels + {out['launches_compiled']['aten_ops']} aten ops); "
        f"bytes moved baseline {out['bytes_moved_baseline'] / 1e6:.1f} MB, lean eager {out['bytes_moved_lean'] / 1e6:.1f} MB "
        f"({out['bytes_ratio_lean']:.2f}x), lean compiled about {out['bytes_moved_compiled'] / 1e6:.1f} MB "
        f"({out['bytes_ratio_compiled']:.2f}x); compile {out['compile_s']:.0f} s; agent-updates/s (interleaved "
        f"medians) baseline {out['agent_updates_per_s_baseline']:.1f}, lean eager {out['agent_updates_per_s_lean']:.1f}, "
        f"lean compiled {out['agent_updates_per_s_compiled']:.1f}")
    return out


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


def bench_interleaved(size: str, G: int, device="cpu", min_time: float = 1.0, max_rounds: int = 30) -> dict:
    """Throughput ratio lean / baseline from alternating updates of the two paths (one each per
    round, after one warm-up each): the median time per update of each path, so a load that
    changes during the run (a shared machine) affects both alike."""
    agents = {p: _setup_update(size, G, device, p) for p in ("baseline", "lean")}
    for a, args in agents.values():
        a.update(*args)
    med, rounds = _interleaved_medians(agents, device, min_time, max_rounds)
    return {"size": size, "G": G, "rounds": rounds, "median_s_per_update": med,
            "agent_updates_per_s": {p: G / m for p, m in med.items()}, "speedup": med["baseline"] / med["lean"]}


def bench_trainer(G: int, device="cpu", steps: int = 60, path: str = "lean") -> dict:
    """Reduced-size trainer on Four-Rooms, k = 10: ms per agent step in collection, update,
    and one evaluation (50 episodes) of the whole population; host syncs (and ops) of one
    training step (collect + update), counted."""
    from fb_core.train.config import make_config
    from fb_core.train.trainer import PopulationTrainer

    cfgs = [make_config("reduced", k=10, seed=i, steps=steps, warmup_steps=20, sim=SIMS[path],
                        adam=ADAMS[path]) for i in range(G)]
    with tempfile.TemporaryDirectory() as tmp:
        tr = PopulationTrainer(cfgs, [pathlib.Path(tmp) / str(i) for i in range(G)], device=device, log=lambda *a: None,
                               options=PATHS[path])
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
    return {"G": G, "path": path, "collect_ms_per_step": 1e3 * (t1 - t0) / steps, "update_ms_per_step": 1e3 * (t2 - t1) / steps,
            "eval_s": t3 - t2, "train_agent_updates_per_s": G * steps / (t2 - t0),
            "syncs_per_training_step": cost.syncs, "sync_kinds": dict(cost.sync_names), "ops_per_training_step": cost.ops}


def run_bench(device="cpu", populations=(1, 8, 32, 64), sizes=("reduced", "paper"), min_time: float = 1.0,
              log=print, trainer_populations=(1, 8), trainer_steps: int = 60, paths=("baseline", "lean"),
              warmup: int = 2) -> dict:
    """Both paths side by side for every size and population; `ratios` holds lean / baseline
    of every proxy and of the throughput per (size, G)."""
    torch.set_flush_denormal(True)
    out = {"device": str(device), "torch_threads": torch.get_num_threads(), "cpu_count": os.cpu_count(),
           "load_average_start": list(os.getloadavg()), "paths": {p: PATHS[p].as_dict() | {"sim": SIMS[p], "adam": ADAMS[p]} for p in paths},
           "update": [], "trainer": [], "ratios": []}
    for size in sizes:
        for G in populations:
            rows = {}
            for path in paths:  # interleaved: the same machine load for both paths
                r = bench_update(size, G, device, min_time, path=path, warmup=warmup)
                log(f"update {size:7s} G={G:3d} {path:8s}: {r['agent_updates_per_s']:8.1f} agent-updates/s, "
                    f"{r['ops_per_update']:5d} ops, {r['bytes_moved_per_agent_update'] / 1e6:8.1f} MB moved and "
                    f"{r['bytes_allocated_per_agent_update'] / 1e6:8.1f} MB allocated per agent-update, {r['syncs_per_update']} syncs")
                out["update"].append(r)
                rows[path] = r
            if "baseline" in rows and "lean" in rows:
                b, n = rows["baseline"], rows["lean"]
                ab = bench_interleaved(size, G, device, min_time)
                log(f"interleaved {size:7s} G={G:3d}: lean / baseline throughput {ab['speedup']:.2f}x "
                    f"({ab['rounds']} rounds, medians)")
                out["ratios"].append({"size": size, "G": G, **{k: n[k] / b[k] for k in (
                    "ops_per_update", "bytes_moved_per_update", "bytes_allocated_per_update", "agent_updates_per_s")},
                    "agent_updates_per_s_interleaved": ab["speedup"]})
    for G in trainer_populations:
        for path in paths:
            r = bench_trainer(G, device, trainer_steps, path=path)
            log(f"trainer reduced G={G} {path:8s}: collect {r['collect_ms_per_step']:.1f} ms/step, update {r['update_ms_per_step']:.1f} ms/step, "
                f"eval {r['eval_s']:.1f} s, {r['train_agent_updates_per_s']:.1f} agent-updates/s, "
                f"{r['syncs_per_training_step']} host syncs per training step")
            out["trainer"].append(r)
    by = {(r["size"], r["G"]): r["agent_updates_per_s"] for r in out["update"] if r["path"] == paths[-1]}
    gmax = max(populations)
    for size in sizes:
        if (size, 1) in by and (size, gmax) in by:
            key = "population_speedup" if size == "reduced" else f"population_speedup_{size}"
            out[key] = by[(size, gmax)] / by[(size, 1)]
    out["population_speedup_G"] = gmax
    out["paper_updates_per_s_2080ti"] = 1e6 / (12 * 3600)
    out["load_average_end"] = list(os.getloadavg())
    return out
