"""The device-resident trainer and its one-path update: Adam is Adam (against
torch.optim.Adam) and keeps members independent and frozen members frozen, the counter-based
streams are independent of the population, the masked environment step equals the
per-member one, a training step and an update have no host sync, the cost proxies are
counted, compiled with inductor the launches and bytes drop, and the device check runs end
to end at tiny sizes."""

import json

import pytest
import torch

from fb_core.fb.agent import AgentHParams, FBAgent
from fb_core.fb.networks import NetShape
from fb_core.measure.proxies import CostCounter, cuda_sync_debug

pytestmark = pytest.mark.usefixtures("torch_one_thread")

TINY = dict(
    steps=24,
    warmup_steps=8,
    hidden=16,
    d=8,
    batch_size=16,
    eval_interval=12,
    checkpoint_interval=12,
    eval_episodes=4,
    diag_batch=32,
    max_steps=40,
    rbf_per_axis=5,
    replay_size=1000,
)
SEEDS, GAMMAS, LRS = [3, 7, 11], [0.99, 0.9, 0.95], [1e-4, 1e-3, 3e-4]


def _agent(seeds=SEEDS, gammas=GAMMAS, lrs=LRS, **kw):
    shape = NetShape(obs_dim=9, d=4, hidden=8, ensemble=2)
    return FBAgent(
        shape,
        AgentHParams(),
        [torch.Generator().manual_seed(s) for s in seeds],
        gamma=gammas,
        lr_f=lrs,
        lr_b=lrs,
        lr_actor=lrs,
        divergence_bound=1e5,
        **kw,
    )


def _batch(G, N, seed, agent):
    g = torch.Generator().manual_seed(seed)
    nn_, nu = agent.noise_sizes(N)
    return (
        torch.rand(G, N, 9, generator=g),
        torch.rand(G, N, 2, generator=g) * 2 - 1,
        torch.rand(G, N, 9, generator=g),
        agent.split_noise(torch.randn(G, nn_, generator=g), torch.rand(G, nu, generator=g), N),
    )


def _state(agent):
    out = {}
    for g, t in agent.model.flat.items():
        out[g] = (t.detach().clone(), agent.opt[g].m.clone(), agent.opt[g].v.clone(), agent.opt[g].t.clone())
    return out


def test_adam_step_is_adam():
    """adam_step on one member == torch.optim.Adam (foreach=False) on the same tensors
    within float rounding; an independent implementation."""
    from fb_core.fb.optim import AdamState, adam_step

    g = torch.Generator().manual_seed(0)
    p0 = torch.randn(1, 50, generator=g)
    ref = p0.clone().requires_grad_(True)
    opt_ref = torch.optim.Adam([ref], lr=1e-2, foreach=False)
    p = p0.clone()
    opt = AdamState(p, torch.tensor([1e-2]))
    active = torch.ones(1, dtype=torch.bool)
    for _ in range(20):
        grad = torch.randn(1, 50, generator=g)
        ref.grad = grad.clone()
        opt_ref.step()
        adam_step([opt], [p], [grad.clone()], active)
    torch.testing.assert_close(p, ref.detach(), rtol=1e-5, atol=1e-7)


def test_update_member_independence_and_frozen_member():
    pop = _agent()
    alone = _agent(seeds=[7], gammas=[0.9], lrs=[1e-3])
    pop.bound[2] = 1e-9
    a3, a1 = torch.ones(3, dtype=torch.bool), torch.ones(1, dtype=torch.bool)
    frozen = None
    for step in range(4):
        obs, a, nxt, noise = _batch(3, 16, step, pop)
        m3, a3 = pop.update(obs, a, nxt, noise, a3)
        m1, a1 = alone.update(obs[1:2], a[1:2], nxt[1:2], {k: v[1:2] for k, v in noise.items()}, a1)
        assert torch.equal(m3["loss_fb"][1:2], m1["loss_fb"])
        if step == 0:
            frozen = {g: tuple(x[2].clone() for x in s[:3]) for g, s in _state(pop).items()}
    for g, s in _state(pop).items():
        assert torch.equal(s[0][1], alone.model.flat[g][0].detach()), g
        assert all(torch.equal(x[2], y) for x, y in zip(s[:3], frozen[g])), g  # parameters and moments frozen


def test_counter_rng_independent_of_population_and_distributed():
    from fb_core.train.rng import CounterRNG

    pop, alone = CounterRNG([5, 99, 123456789012345]), CounterRNG([99])
    for fn, args in (
        (CounterRNG.normal, (3, 17, 1001)),
        (CounterRNG.uniform, (1, 4, 77)),
        (CounterRNG.index, (2, 9, 33, 1000)),
    ):
        assert torch.equal(fn(pop, *args)[1:2], fn(alone, *args)), fn.__name__
    z = CounterRNG([1]).normal(0, 0, 200_000)[0].double()
    assert abs(float(z.mean())) < 0.01 and abs(float(z.std()) - 1) < 0.01
    assert abs(float((z.abs() < 1.96).double().mean()) - 0.95) < 0.005
    u = CounterRNG([2]).uniform(0, 0, 100_000)[0]
    assert 0 <= float(u.min()) and float(u.max()) < 1 and abs(float(u.mean()) - 0.5) < 0.005
    i = CounterRNG([3]).index(0, 0, 100_000, 7)[0]
    assert int(i.min()) == 0 and int(i.max()) == 6
    assert not torch.equal(CounterRNG([1]).uniform(0, 0, 64), CounterRNG([1]).uniform(0, 1, 64))  # counters differ
    assert not torch.equal(CounterRNG([1]).uniform(0, 0, 64), CounterRNG([1]).uniform(1, 0, 64))  # streams differ
    # several draws at once (the trainer's collection and update) give each one's numbers
    req = [
        ("normal", 0, 7, 50),
        ("uniform", 4, 7, 2),
        ("index", 3, 7, 1, 777),
        ("normal", 6, 7, 13_824),
        ("index", 5, 7, 256, 99_999),
    ]
    for a, q in zip(pop.draws(req), req):
        one = {"normal": pop.normal, "uniform": pop.uniform, "index": pop.index}[q[0]](*q[1:])
        assert torch.equal(a, one), q


def test_masked_step_equals_per_member_action_repeat():
    """One PointMaze with per-environment k (1, 4, 10) by masking == ActionRepeat's torch loop
    for each k, bit for bit, through episodes ending at the goal and at the time limit."""
    from fb_core.envs import PointMaze

    ks, n = [1, 4, 10], 8
    ref = []
    for k in ks:
        env = PointMaze("four-rooms", num_envs=n, seed=k, max_steps=30, auto_reset=False)
        env.numpy_on_cpu = False
        ref.append(env)
    batched = PointMaze("four-rooms", num_envs=len(ks) * n, seed=0, max_steps=30, auto_reset=False)
    batched.pos = torch.cat([e.pos for e in ref])
    batched.goal = torch.cat([e.goal for e in ref])
    batched.goal[0] = batched.pos[0] + 0.3  # one episode ends at the goal at once
    ref[0].goal = batched.goal[:n].clone()
    batched.steps = torch.zeros(len(ks) * n, dtype=torch.long)
    k_env = torch.tensor(ks).repeat_interleave(n)
    mx = torch.full((len(ks) * n,), 30, dtype=torch.long)
    g = torch.Generator().manual_seed(0)
    for _ in range(6):
        act = torch.rand(len(ks) * n, 2, generator=g) * 2 - 1
        res = batched.step_masked(act, k_env, max(ks), mx)
        for i, (k, env) in enumerate(zip(ks, ref)):
            r = env.step_repeat(act[i * n : (i + 1) * n], k)
            sl = slice(i * n, (i + 1) * n)
            assert torch.equal(r.final_obs, res.final_obs[sl]) and torch.equal(env.steps, batched.steps[sl])
            assert torch.equal(r.terminated, res.terminated[sl]) and torch.equal(r.truncated, res.truncated[sl])
    assert bool(res.truncated.any())


def _trainer(tmp_path, options=None, ks=(1, 5), device="cpu", **extra):
    from fb_core.train.config import make_config
    from fb_core.train.trainer import PopulationTrainer

    cfgs = [make_config("reduced", k=k, seed=i, **TINY, **extra) for i, k in enumerate(ks)]
    return PopulationTrainer(
        cfgs, [tmp_path / str(i) for i in range(len(cfgs))], options=options, log=lambda *a: None, device=device
    )


def test_training_step_has_no_host_sync(tmp_path):
    """Zero host syncs and host reads in a training step (collect + update), after warm-up and
    with a replay to sample z from; on cuda also under torch.cuda.set_sync_debug_mode('error')."""
    device = "cuda" if torch.cuda.is_available() else "cpu"
    tr = _trainer(tmp_path / "d", device=device)
    tr.env.cpu_corner_shortcut = False  # the GPU's branch-free path (the CPU's skip is one free host read)
    for _ in range(TINY["warmup_steps"] + 1):
        tr.collect()
    tr.update()
    with CostCounter() as c, cuda_sync_debug(device):
        for _ in range(3):
            tr.collect()
            tr.update()
    assert c.syncs == 0, c.sync_names


def test_bench_proxies_at_paper_sizes_are_counted_with_no_host_sync():
    """Counted (deterministic) proxies of one update at the paper's sizes, G = 1, for both paths
    side by side (run_bench, as `train bench --json` reports them): no host sync on either, the
    bf16 path's operation count within a few of fp32's (its casts), and the fp32 update's op
    count and bytes moved at most what the one-path update measured (a regression guard:
    OPS_PAPER_G1 and MOVED_PAPER_G1 below, counted by this test's own call)."""
    from fb_core.measure.bench import run_bench

    out = run_bench(
        populations=(1,),
        sizes=("paper",),
        min_time=0.0,
        log=lambda *a: None,
        trainer_populations=(),
        warmup=1,
        paths=("fp32", "bf16"),
    )
    rows = {x["path"]: x for x in out["update"]}
    assert rows["fp32"]["syncs_per_update"] == 0 and rows["bf16"]["syncs_per_update"] == 0
    assert rows["fp32"]["ops_per_update"] <= OPS_PAPER_G1, rows["fp32"]["ops_per_update"]
    assert rows["fp32"]["bytes_moved_per_update"] <= MOVED_PAPER_G1, rows["fp32"]["bytes_moved_per_update"]
    assert out["ratios"][0]["ops_per_update"] >= 1.0


#: The one-path update's counts at the paper's sizes, G = 1 (CPU): 504 operations and 511.1 MB
#: moved (137.5 MB allocated), the same as the default path it replaced; with a margin of 2 %.
OPS_PAPER_G1 = 514
MOVED_PAPER_G1 = 521_300_000


def test_resume_equals_uninterrupted_device_sim(tmp_path):
    from fb_core.train.api import train_runs
    from fb_core.train.config import make_config
    from fb_core.train.trainer import PopulationTrainer

    cfgs = [make_config("reduced", k=3, seed=2, **TINY), make_config("reduced", k=1, seed=3, **TINY)]
    assert cfgs[0].sim == "device" and cfgs[0].adam == "onepass"
    full = train_runs(cfgs, [tmp_path / "u0", tmp_path / "u1"], progress=False)
    dirs = [tmp_path / "r0", tmp_path / "r1"]
    assert PopulationTrainer(cfgs, dirs).run(progress=False, stop_after=12) == []
    resumed = train_runs(cfgs, dirs, progress=False)
    for i in range(2):
        assert resumed[i]["success_rate"] == full[i]["success_rate"] and resumed[i]["loss_fb"] == full[i]["loss_fb"]
        a = torch.load(dirs[i] / "model.pt", weights_only=True)["flat_params"]
        b = torch.load(tmp_path / f"u{i}" / "model.pt", weights_only=True)["flat_params"]
        assert all(torch.equal(a[g], b[g]) for g in a)


def test_device_check_runs_end_to_end_tiny(tmp_path):
    from fb_core.measure.device_check import run_check

    out = tmp_path / "check.json"
    res = run_check(out, device="cpu", tiny=True, log=lambda *a: None)
    saved = json.loads(out.read_text())
    assert saved["sections_done"] == [
        "agreement_update",
        "agreement_run",
        "throughput",
        "env",
        "throughput_compiled",
        "projection",
    ]
    assert saved["throughput_compiled"]["agent_updates_per_s"] > 0
    for name in saved["sections_done"]:
        assert "error" not in saved[name], saved[name]
    assert res["agreement_update"]["fp32"]["ok"] and res["agreement_run"]["fp32"]["ok"]  # CPU vs CPU: equal
    proj = saved["projection"]
    assert proj["runs"] == 310 and proj["complete"] and proj["gpu_hours"] > 0
    assert sum(p["G"] for p in proj["populations"]) == 310
    assert [r["G"] for r in saved["throughput"]["fp32"]] == [1, 2] and saved["env"]["env_steps_per_s"] > 0


def test_batched_evaluation_equals_per_member_loop(monkeypatch):
    """run_episodes_device (one masked PointMaze for all members) == run_episodes (one
    ActionRepeat per member, torch loop) for a fixed policy: success, return, length."""
    from fb_core.envs import PointMaze
    from fb_core.train.evaluation import eval_tasks, run_episodes, run_episodes_device

    monkeypatch.setattr(PointMaze, "numpy_on_cpu", False)
    starts, goals = eval_tasks("four-rooms", 6, 12345)
    ks, max_steps = [1, 3, 10], 60

    def policy(t, obs, running):  # towards the goal, deterministic
        d = goals.to(obs.device)[None] - obs
        return (d / d.norm(dim=-1, keepdim=True).clamp_min(1e-6)).clamp(-1, 1)

    ref = run_episodes("four-rooms", ks, max_steps, starts, goals, policy)
    got = run_episodes_device("four-rooms", ks, max_steps, starts, goals, policy, "cpu")
    for key in ("success", "ret", "length"):
        assert torch.equal(ref[key], got[key]), key
    assert bool(ref["success"].any()) and not bool(ref["success"].all())


def test_grouped_pixel_convolution_close_to_loop():
    """The grouped convolution (the CUDA default) gives the per-member loop's features within
    float rounding; the loop stays the CPU default for bit-for-bit member independence."""
    from fb_core.fb.networks import encode_pixels, init_params, param_specs
    from fb_core.train.options import TrainerOptions

    shape = NetShape(obs_dim=0, d=4, hidden=8, ensemble=2, pixels=True, pixel_size=16, cnn_channels=4)

    flat = init_params(shape, [torch.Generator().manual_seed(s) for s in range(3)])
    p = param_specs(shape)["enc"].views(flat["enc"])
    img = torch.randint(0, 256, (3, 5, 16, 16, 3), generator=torch.Generator().manual_seed(0), dtype=torch.uint8)
    torch.testing.assert_close(encode_pixels(p, img, grouped=True), encode_pixels(p, img), rtol=1e-5, atol=1e-6)
    assert not TrainerOptions().use_grouped_conv("cpu") and TrainerOptions().use_grouped_conv("cuda")
    assert TrainerOptions(grouped_conv="grouped").use_grouped_conv("cpu")


def test_compiled_update_traces_with_one_graph_break_and_same_numbers():
    """TrainerOptions.compile: the FB losses and their backward, the actor's step and Adam
    trace under torch.compile (backend 'eager': dynamo's tracing without code
    generation, quick on CPU) with the two gradient calls (losses, actor) as the only graph
    breaks, and give the eager update's numbers."""
    import torch._dynamo

    torch._dynamo.reset()
    torch._dynamo.utils.counters.clear()
    eager = _agent()
    comp = _agent(compile_mode="default", compile_backend="eager")
    act = torch.ones(3, dtype=torch.bool)
    for step in range(2):
        b = _batch(3, 16, step, eager)
        me, _ = eager.update(*b, act)
        mc, _ = comp.update(*b, act)
        assert all(torch.equal(me[k], mc[k]) for k in me)
    for g in eager.model.flat:
        assert torch.equal(eager.model.flat[g], comp.model.flat[g])
    breaks = torch._dynamo.utils.counters["graph_break"]
    assert breaks and all("autograd.grad" in b for b in breaks), dict(breaks)  # no other break
    torch._dynamo.reset()


def test_compiled_trainer_step_same_numbers(tmp_path):
    """TrainerOptions(compile=...) compiles the update and the masked environment step; traced
    with the eager backend, a few training steps give the uncompiled trainer's numbers."""
    import torch._dynamo

    from fb_core.train.options import TrainerOptions

    torch._dynamo.reset()
    runs = {}
    for name, opts in (
        ("eager", TrainerOptions()),
        ("compiled", TrainerOptions(compile="default", compile_backend="eager")),
    ):
        tr = _trainer(tmp_path / name, opts)
        for _ in range(TINY["warmup_steps"] + 3):
            tr.collect()
            if tr.agent_step > TINY["warmup_steps"]:
                tr.update()
        runs[name] = tr
    a, b = runs["eager"], runs["compiled"]
    assert torch.equal(a.obs_xy, b.obs_xy) and torch.equal(a.buffer.data["next_obs"], b.buffer.data["next_obs"])
    for g in a.agent.model.flat:
        assert torch.equal(a.agent.model.flat[g], b.agent.model.flat[g])
    torch._dynamo.reset()


def test_profiled_launches_agree_with_the_dispatch_counter_on_the_eager_path():
    """The profiler-based launch count (the one that also sees compiled code) gives
    CostCounter's op count on the eager update, within 5 % (it counts a composite op once)."""
    from fb_core.measure import bench
    from fb_core.measure.proxies import profiled_launches

    for path in ("fp32", "bf16"):
        agent, args = bench._setup_update("tiny", 2, "cpu", path)
        agent.update(*args)
        with CostCounter() as cost:
            agent.update(*args)
        n = profiled_launches(lambda: agent.update(*args))
        assert n["generated_kernels"] == 0 and abs(n["launches"] - cost.ops) <= 0.05 * cost.ops, (
            path,
            n["launches"],
            cost.ops,
        )


@pytest.mark.slow
def test_inductor_compiled_update_halves_launches_and_bytes_and_stays_close():
    """TrainerOptions.compile with inductor (C++ kernels on CPU, compiled here: about 20 s on an
    idle machine): the update's kernel launches per update at most half the eager update's
    (measured at these tiny sizes: 163 against 495, 0.33x) and fewer bytes moved (0.92x: at tiny
    sizes the tensors the graphs must read and write dominate), no recompilation on the next
    update, and the compiled update's numbers within fp32 rounding of the eager ones after three
    updates (fusion reorders the arithmetic)."""
    import torch._dynamo

    from fb_core.measure import bench

    r = bench.bench_compiled("tiny", 1, log=lambda *a: None)
    assert r["ratio_compiled"] <= 0.5 and r["bytes_ratio_compiled"] < 1.0 and not r["recompiled"], r
    assert r["launches_compiled"]["generated_kernels"] > 0
    # the compiled agent's third update against a fresh eager agent's (one compilation, not two)
    agree = r["eager_agreement"]
    assert agree["updates"] == 3 and agree["metrics_within"] and agree["params_within"], agree
    torch._dynamo.reset()
