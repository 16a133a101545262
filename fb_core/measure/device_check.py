"""The device check: everything a GPU session should measure, in one call that writes JSON
as it goes (each section is written as soon as it is done, so a killed check keeps what it
measured). `python benchmarks/device_check.py --out check.json` (cuda if available);
`tiny=True` runs the same code at tiny sizes on CPU (the test suite does).

Sections:
1. `agreement_update`: one update's losses and gradients on the device against CPU, from the
   same parameters and inputs, at the paper's sizes (G = 2), fp32 and TF32. Tolerances
   (relative, L2 over each group's gradient; losses each): fp32 1e-3 (gradients) and 1e-4
   (losses); TF32 5e-2 and 1e-2.
2. `agreement_run`: a short reduced-size training run (sim='device': the same random integers
   on both devices, so only float rounding differs) on the device and on CPU; the means of
   the training losses over the run must agree within 2e-2 (fp32) and 2e-1 (TF32), relative.
3. `throughput`: agent-updates/s of the update (fp32 path) for G = 1, 8, 32, 64 at the
   paper's sizes, with the bf16 path at G = 8 beside it; peak device memory.
4. `env`: base environment steps/s of the batched PointMaze at N = 65536 (k = 1 steps of
   `step_masked`, every environment active).
4b. `throughput_compiled`: agent-updates/s of the update under torch.compile
   (inductor, mode 'default') at G = 64, paper sizes, and its compile time.
5. `projection`: for every population of the full profile (as the sweep plans them, at
   most 64 members), a few trainer steps of that very population (its k's, d, obs), one
   evaluation and one checkpoint, timed; projected hours = warm-up collection + steps x
   (time per training step) + evaluations x (time per evaluation) + checkpoints x (time per
   checkpoint); summed over the profile. Populations not reached within the time budget
   are projected from the measured ones with the most similar shape (marked `estimated`).
"""

from __future__ import annotations

import json
import math
import pathlib
import tempfile
import time

import torch

from fb_core.io import atomic_write_json

TOL = {"fp32": {"grad": 1e-3, "loss": 1e-4, "run": 2e-2}, "tf32": {"grad": 5e-2, "loss": 1e-2, "run": 2e-1}}


def _sync(device):
    if torch.device(device).type == "cuda":
        torch.cuda.synchronize()


def _set_tf32(device, on: bool) -> None:
    if torch.device(device).type == "cuda":
        torch.backends.cuda.matmul.allow_tf32 = on
        torch.backends.cudnn.allow_tf32 = on


def _rel(a: torch.Tensor, b: torch.Tensor) -> float:
    a, b = a.double().cpu(), b.double().cpu()
    return float((a - b).norm() / b.norm().clamp_min(1e-30))


def agreement_update(device, tiny: bool) -> dict:
    from fb_core.fb.agent import AgentHParams, FBAgent
    from fb_core.fb.networks import NetShape

    o, d, h, N = (9, 8, 16, 32) if tiny else (441, 100, 256, 512)
    shape = NetShape(obs_dim=o, d=d, hidden=h, ensemble=2)
    G = 2

    def agent(dev):
        return FBAgent(
            shape,
            AgentHParams(),
            [torch.Generator().manual_seed(s) for s in range(G)],
            gamma=0.95,
            lr_f=1e-4,
            lr_b=1e-4,
            lr_actor=1e-4,
            divergence_bound=1e9,
            device=dev,
        )

    g = torch.Generator().manual_seed(0)
    obs, nxt = torch.rand(G, N, o, generator=g), torch.rand(G, N, o, generator=g)
    act = torch.rand(G, N, 2, generator=g) * 2 - 1
    ref = agent("cpu")
    nn_, nu = ref.noise_sizes(N)
    nrm, uni = torch.randn(G, nn_, generator=g), torch.rand(G, nu, generator=g)

    def grads(a, dev):
        noise = a.split_noise(nrm.to(dev), uni.to(dev), N)
        # the losses of every group and their gradients from the same parameters (no step between)
        groups = [g for g in a.model.flat if g != "actor"]
        m, ok, gr, feat, z = a.fb_grads(
            {g: a.leaves(g) for g in groups}, slice(None), obs.to(dev), act.to(dev), nxt.to(dev), noise
        )
        m_actor, _, g_actor = a.actor_grad(a.leaves("actor"), feat, z, noise["eps_actor"])
        return ({k: v.detach().cpu() for k, v in {**m, **m_actor}.items()}, [x.detach().cpu() for x in [*gr, g_actor]])

    m_cpu, g_cpu = grads(ref, "cpu")
    out = {"sizes": {"obs": o, "d": d, "hidden": h, "batch": N, "G": G}, "device": str(device)}
    for prec in ("fp32", "tf32"):
        _set_tf32(device, prec == "tf32")
        m_dev, g_dev = grads(agent(device), device)
        loss_err = {k: float(((m_dev[k] - m_cpu[k]).abs() / m_cpu[k].abs().clamp_min(1e-6)).max()) for k in m_cpu}
        grad_err = [_rel(x, y) for x, y in zip(g_dev, g_cpu)]
        tol = TOL[prec]
        out[prec] = {
            "loss_rel_err": loss_err,
            "grad_rel_err": grad_err,
            "tol": tol,
            "ok": max(loss_err.values()) <= tol["loss"] and max(grad_err) <= tol["grad"],
        }
    _set_tf32(device, False)
    return out


def agreement_run(device, tiny: bool) -> dict:
    from fb_core.train.config import make_config
    from fb_core.train.options import TrainerOptions
    from fb_core.train.trainer import TRAIN_METRICS, PopulationTrainer

    kw = (
        dict(
            steps=3,
            warmup_steps=4,
            hidden=16,
            d=8,
            batch_size=16,
            eval_interval=10,
            checkpoint_interval=10,
            eval_episodes=2,
            diag_batch=16,
            max_steps=20,
            rbf_per_axis=5,
            replay_size=1000,
        )
        if tiny
        else dict(steps=30, warmup_steps=50, eval_interval=30, checkpoint_interval=30, eval_episodes=4, max_steps=100)
    )
    cfgs = [make_config("reduced", k=k, seed=s, **kw) for s, k in ((0, 1), (1, 10))]

    def run(dev, tf32):
        with tempfile.TemporaryDirectory() as tmp:
            tr = PopulationTrainer(
                cfgs,
                [pathlib.Path(tmp) / str(i) for i in range(len(cfgs))],
                device=dev,
                log=lambda *a: None,
                options=TrainerOptions(tf32=tf32),
            )
            total = cfgs[0].warmup_steps + cfgs[0].steps
            while tr.agent_step < total:
                tr.collect()
                if tr.agent_step > cfgs[0].warmup_steps:
                    tr.update()
            return {m: (tr.acc[m] / max(tr.acc_n, 1)).cpu() for m in TRAIN_METRICS}

    ref = run("cpu", False)
    out = {"updates": cfgs[0].steps, "G": len(cfgs)}
    for prec in ("fp32", "tf32"):
        got = run(device, prec == "tf32")
        err = {m: float(((got[m] - ref[m]).abs() / ref[m].abs().clamp_min(1e-3)).max()) for m in ref}
        out[prec] = {"rel_err": err, "tol": TOL[prec]["run"], "ok": max(err.values()) <= TOL[prec]["run"]}
    _set_tf32(device, False)
    return out


def throughput(device, tiny: bool, populations=(1, 8, 32, 64), min_time: float = 2.0) -> dict:
    from fb_core.measure import bench

    size = "tiny" if tiny else "paper"
    if torch.device(device).type == "cuda":
        torch.cuda.reset_peak_memory_stats()
    rows = []
    for G in populations:
        rows.append(bench.bench_update(size, G, device, min_time, path="fp32", warmup=1 if tiny else 2))
    g_base = populations[min(1, len(populations) - 1)]
    base = bench.bench_update(size, g_base, device, min_time, path="bf16", warmup=1 if tiny else 2)
    peak = torch.cuda.max_memory_allocated() if torch.device(device).type == "cuda" else None
    keep = ("G", "path", "agent_updates_per_s", "ms_per_agent_update", "ops_per_update", "bytes_moved_per_agent_update")
    return {
        "size": size,
        "fp32": [{k: r[k] for k in keep} for r in rows],
        "bf16": {k: base[k] for k in keep},
        "peak_memory_bytes": peak,
    }


def throughput_compiled(device, tiny: bool, G: int = 64, mode: str = "default", min_time: float = 2.0) -> dict:
    """Agent-updates/s of the update under torch.compile (TrainerOptions.compile: the FB
    losses and their backward, the actor's step, Adam) at the paper's sizes,
    and the compile time (the first update). Tiny: traced with the 'eager' backend (the code
    path, no code generation); otherwise inductor."""
    import torch._dynamo

    from fb_core.measure import bench

    size, backend = ("tiny", "eager") if tiny else ("paper", "inductor")
    torch._dynamo.reset()
    agent, args = bench._setup_update(size, G, device, "fp32", compile_mode=mode, compile_backend=backend)
    t0 = time.perf_counter()
    agent.update(*args)
    _sync(device)
    compile_s = time.perf_counter() - t0
    agent.update(*args)
    _sync(device)
    reps, t0 = 0, time.perf_counter()
    while reps < 3 or (time.perf_counter() - t0 < min_time and reps < 200):
        agent.update(*args)
        reps += 1
    _sync(device)
    rate = G * reps / (time.perf_counter() - t0)
    torch._dynamo.reset()
    return {
        "size": size,
        "G": G,
        "mode": mode,
        "backend": backend,
        "compile_s": compile_s,
        "updates": reps,
        "agent_updates_per_s": rate,
    }


def env_rate(device, tiny: bool, steps: int = 50) -> dict:
    from fb_core.envs import PointMaze

    N = 1024 if tiny else 65536
    env = PointMaze("four-rooms", num_envs=N, device=device, seed=0)
    g = torch.Generator(device=device).manual_seed(0)
    k = torch.ones(N, dtype=torch.long, device=device)
    mx = torch.full((N,), 10**9, dtype=torch.long, device=device)
    acts = torch.rand(steps + 5, N, 2, generator=g, device=device) * 2 - 1
    for i in range(5):
        env.step_masked(acts[i], k, 1, mx)
    _sync(device)
    t0 = time.perf_counter()
    for i in range(steps):
        env.step_masked(acts[5 + i], k, 1, mx)
    _sync(device)
    wall = time.perf_counter() - t0
    return {"num_envs": N, "steps": steps, "env_steps_per_s": N * steps / wall}


def _population_cost(configs, device, steps: int = 8) -> dict:
    """Time per training step, per evaluation and per checkpoint of one population (seconds)."""
    from fb_core.train.trainer import PopulationTrainer

    with tempfile.TemporaryDirectory() as tmp:
        dirs = [pathlib.Path(tmp) / str(i) for i in range(len(configs))]
        for p in dirs:
            p.mkdir()
        tr = PopulationTrainer(configs, dirs, device=device, log=lambda *a: None)
        for _ in range(3):
            tr.collect()
        _sync(device)
        t0 = time.perf_counter()
        for _ in range(steps):
            tr.collect()
        _sync(device)
        t_collect = (time.perf_counter() - t0) / steps
        tr.update()  # warm-up
        _sync(device)
        t0 = time.perf_counter()
        for _ in range(steps):
            tr.collect()
            tr.update()
        _sync(device)
        t_step = (time.perf_counter() - t0) / steps
        t0 = time.perf_counter()
        tr.evaluate()
        _sync(device)
        t_eval = time.perf_counter() - t0
        t0 = time.perf_counter()
        tr.save_checkpoints()
        t_ckpt = time.perf_counter() - t0
    return {"collect_s": t_collect, "step_s": t_step, "eval_s": t_eval, "checkpoint_s": t_ckpt}


def projection(
    device,
    tiny: bool,
    deadline: float,
    profile: str = "full",
    max_population: int = 64,
    max_measured: int | None = None,
) -> dict:
    from fb_core.experiments.backend import DEFAULT_BACKEND
    from fb_core.experiments.executors import plan_populations
    from fb_core.experiments.figures import profile_runs
    from fb_core.train.config import config_from_dict

    runs = profile_runs(profile)
    pops = plan_populations([r.config for r in runs], DEFAULT_BACKEND, max_population)
    rows, measured = [], {}
    for pop in pops:
        cfgs = [config_from_dict(c) for c in pop]
        c0 = cfgs[0]
        shape = (c0.obs, c0.d, c0.hidden, c0.batch_size, len(cfgs))
        row = {
            "G": len(cfgs),
            "obs": c0.obs,
            "env": c0.env,
            "d": c0.d,
            "steps": c0.steps,
            "ks": sorted({c.k for c in cfgs}),
            "evaluations": math.ceil(c0.steps / c0.eval_interval),
            "checkpoints": math.ceil(c0.steps / c0.checkpoint_interval),
        }
        run_cfgs = cfgs
        if tiny:  # the same population structure (G, k's) at tiny sizes
            import dataclasses

            run_cfgs = [
                dataclasses.replace(
                    c,
                    hidden=16,
                    d=8,
                    batch_size=16,
                    eval_episodes=2,
                    diag_batch=16,
                    max_steps=10,
                    rbf_per_axis=5,
                    replay_size=1000,
                    cnn_channels=4,
                    pixel_size=16,
                    warmup_steps=4,
                )
                for c in cfgs[:3]
            ]
        if shape in measured:
            cost, row["estimated"] = measured[shape], False
        elif time.perf_counter() < deadline and (max_measured is None or len(measured) < max_measured):
            cost = measured[shape] = _population_cost(run_cfgs, device, steps=2 if tiny else 8)
            row["estimated"] = False
        else:
            near = min(
                measured,
                key=lambda s: (s[0] != shape[0], abs(math.log(s[1] / shape[1])), abs(s[4] - shape[4])),
                default=None,
            )
            if near is None:
                row["estimated"] = True
                rows.append(row)
                continue
            cost, row["estimated"] = measured[near], True
        hours = (
            c0.warmup_steps * cost["collect_s"]
            + c0.steps * cost["step_s"]
            + row["evaluations"] * cost["eval_s"]
            + row["checkpoints"] * cost["checkpoint_s"]
        ) / 3600
        row.update(cost, hours=hours, agent_updates_per_s=len(cfgs) / cost["step_s"])
        rows.append(row)
    total = sum(r.get("hours", 0.0) for r in rows)
    return {
        "profile": profile,
        "runs": len(runs),
        "populations": rows,
        "gpu_hours": total,
        "complete": all("hours" in r for r in rows),
        "tiny_sizes": tiny,
    }


def run_check(out_path, device=None, tiny: bool = False, budget_s: float = 480.0, log=print) -> dict:
    """Run every section, writing `out_path` (JSON) after each; returns the result."""
    t_start = time.perf_counter()
    device = device or ("cuda" if torch.cuda.is_available() else "cpu")
    out_path = pathlib.Path(out_path)
    res = {
        "device": str(device),
        "device_name": torch.cuda.get_device_name() if str(device).startswith("cuda") else "cpu",
        "torch": torch.__version__,
        "tiny": tiny,
        "budget_s": budget_s,
        "sections_done": [],
    }
    if str(device).startswith("cuda"):
        torch.backends.cuda.matmul.allow_tf32 = False
        torch.backends.cudnn.allow_tf32 = False

    def section(name, fn):
        t0 = time.perf_counter()
        try:
            res[name] = fn()
        except Exception as exc:  # a failed section is a result; the others still run
            res[name] = {"error": f"{type(exc).__name__}: {exc}"}
        res[name + "_s"] = time.perf_counter() - t0
        res["sections_done"].append(name)
        res["elapsed_s"] = time.perf_counter() - t_start
        atomic_write_json(out_path, res)
        log(f"{name}: {json.dumps(res[name])[:300]}")

    section("agreement_update", lambda: agreement_update(device, tiny))
    section("agreement_run", lambda: agreement_run(device, tiny))
    section(
        "throughput",
        lambda: throughput(device, tiny, populations=(1, 2) if tiny else (1, 8, 32, 64), min_time=0.0 if tiny else 2.0),
    )
    section("env", lambda: env_rate(device, tiny, steps=5 if tiny else 50))
    section(
        "throughput_compiled",
        lambda: throughput_compiled(device, tiny, G=2 if tiny else 64, min_time=0.0 if tiny else 2.0),
    )
    section(
        "projection",
        lambda: projection(device, tiny, deadline=t_start + budget_s * 0.95, max_measured=2 if tiny else None),
    )
    return res
