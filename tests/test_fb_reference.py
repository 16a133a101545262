"""fb_core's population FB agent against the independent one-agent reference of
tests/fb_reference.py (written from the spec and the reference code bases, not from fb_core),
member by member, plus checks with known answers: the actor's step raises its Q, the targets
move by tau, the diagonal fast path equals the full matrices, evaluation acts with
z = proj(B(goal)), evaluation success on episodes with a known outcome.

The population is driven only through its public API (`FBAgent.update`, `split_noise`,
`noise_sizes`, the named parameter views `agent.params` / `agent.target`)."""

import math

import pytest
import torch
from torch import nn

from fb_core.fb.agent import AgentHParams, FBAgent
from fb_core.fb.networks import NetShape, noisy_action
from fb_core.train.config import INIT_GAINS, agent_hparams, make_config
from tests.fb_reference import ReferenceFB, proj

pytestmark = pytest.mark.usefixtures("torch_one_thread")

MM = {}  # the defaults: Meta Motivo's conventions
#: controllable_agent's conventions where the references differ (the min target, its orthonormality form, F's gain 1)
CA_CONFIG = dict(fb_target_agg="min", orth_form="controllable_agent", f_init_gain="linear")
CA = {
    k: v
    for k, v in agent_hparams(make_config("reduced", **CA_CONFIG)).__dict__.items()
    if k in ("fb_target_agg", "orth_form")
}


# ------------------------------------------------------------------ the bridge: names and copies
def _leaves(ref: ReferenceFB):
    """(module, fb_core group, fb_core layer name, ensemble index) for every layer of ref."""
    nets = [(ref.F, ref.F_target, "F", "F"), (ref.B, ref.B_target, "B", "B"), (ref.actor, None, "actor", "A")]
    if ref.enc is not None:
        nets.append((ref.enc, None, "enc", "E"))
    for net, tgt, group, prefix in nets:
        for path, mod in net.named_modules():
            if not isinstance(mod, (nn.Linear, nn.LayerNorm, nn.Conv2d)):
                continue
            k = 0
            if path.startswith("members."):
                k, path = int(path.split(".")[1]), ".".join(path.split(".")[2:])
            tmod = tgt.get_submodule(".".join(["members", str(k), path]) if group == "F" else path) if tgt else None
            yield mod, tmod, group, f"{prefix}.{path}", k


def _pairs(mod, views, name, g, k):
    """(reference tensor, fb_core tensor in the reference's layout) of one layer."""
    if isinstance(mod, nn.Linear):
        return [(mod.weight, views[f"{name}.w"][g, k].T), (mod.bias, views[f"{name}.b"][g, k, 0])]
    if isinstance(mod, nn.LayerNorm):
        return [(mod.weight, views[f"{name}.g"][g, k, 0]), (mod.bias, views[f"{name}.b"][g, k, 0])]
    return [(mod.weight, views[f"{name}.w"][g, k]), (mod.bias, views[f"{name}.b"][g, k])]


def load_member(ref: ReferenceFB, agent: FBAgent, g: int) -> None:
    """Copy member g's parameters and targets into the reference, then make its optimisers."""
    with torch.no_grad():
        for mod, tmod, group, name, k in _leaves(ref):
            for r, x in _pairs(mod, agent.params[group], name, g, k):
                r.copy_(x)
            if tmod is not None:
                for r, x in _pairs(tmod, agent.target[group], name, g, k):
                    r.copy_(x)
    ref.make_optimisers()


def assert_member_equal(ref: ReferenceFB, agent: FBAgent, g: int, atol: float, rtol: float = 1e-4) -> None:
    for mod, tmod, group, name, k in _leaves(ref):
        for r, x in _pairs(mod, agent.params[group], name, g, k):
            torch.testing.assert_close(
                x.detach(), r.detach(), atol=atol, rtol=rtol, msg=lambda m: f"{name} member {g}: {m}"
            )
        if tmod is not None:
            for r, x in _pairs(tmod, agent.target[group], name, g, k):
                torch.testing.assert_close(x, r.detach(), atol=atol, rtol=rtol, msg=lambda m: f"target {name} {g}: {m}")


# ------------------------------------------------------------------ the population and its data
SEEDS, GAMMAS, LRS = (0, 5, 9), (0.9, 0.95, 0.99), (1e-3, 3e-4, 2e-3)


def _population(conv: dict, pixels: bool = False, saturate: bool = True, **hp):
    if pixels:
        shape = NetShape(obs_dim=0, d=6, hidden=16, ensemble=2, pixels=True, pixel_size=20, cnn_channels=3)
    else:
        shape = NetShape(obs_dim=7, d=6, hidden=16, ensemble=2)
    gens = [torch.Generator().manual_seed(s) for s in SEEDS]
    agent = FBAgent(
        shape,
        AgentHParams(**{**conv, **hp}),
        gens,
        gamma=list(GAMMAS),
        lr_f=list(LRS),
        lr_b=[x / 2 for x in LRS],
        lr_actor=[x * 2 for x in LRS],
        divergence_bound=1e9,
    )
    if saturate:  # a larger last actor layer: many |mu| near 1, so the action clamp matters
        with torch.no_grad():
            agent.params["actor"]["A.out.w"].mul_(8.0)
    return agent


def _reference(agent: FBAgent, g: int, conv: dict, gamma=None, lrs=None) -> ReferenceFB:
    s, hp = agent.shape, agent.hp
    gamma = GAMMAS[g] if gamma is None else gamma
    lr_f, lr_b, lr_actor = (LRS[g], LRS[g] / 2, LRS[g] * 2) if lrs is None else lrs
    ref = ReferenceFB(
        s.feat_dim,
        s.d,
        s.hidden,
        s.ensemble,
        gamma=gamma,
        lr_f=lr_f,
        lr_b=lr_b,
        lr_actor=lr_actor,
        tau=hp.tau,
        orth_coef=hp.orth_coef,
        z_ratio=hp.z_buffer_ratio,
        std=hp.actor_std,
        clip=hp.actor_clip,
        pixels_channels=s.cnn_channels if s.pixels else None,
        **{**dict(fb_target_agg="mean", orth_form="metamotivo"), **conv},
    )
    load_member(ref, agent, g)
    return ref


def _batch(agent: FBAgent, N: int, seed: int):
    G, gen = agent.G, torch.Generator().manual_seed(1000 + seed)
    if agent.shape.pixels:
        side = agent.shape.pixel_size
        obs = torch.randint(0, 256, (G, N, side, side, 3), generator=gen, dtype=torch.uint8)
        nxt = torch.randint(0, 256, (G, N, side, side, 3), generator=gen, dtype=torch.uint8)
    else:
        obs, nxt = (
            torch.rand(G, N, agent.shape.obs_dim, generator=gen),
            torch.rand(G, N, agent.shape.obs_dim, generator=gen),
        )
    action = torch.rand(G, N, 2, generator=gen) * 2 - 1
    nn_, nu = agent.noise_sizes(N)
    noise = agent.split_noise(
        torch.randn(G, nn_, generator=gen), torch.rand(G, nu, generator=gen, dtype=torch.float64), N
    )
    return obs, action, nxt, noise


def _member_noise(noise: dict, g: int) -> dict:
    return {k: v[g].float() for k, v in noise.items()}


CASES = {
    "metamotivo": (MM, False),
    "controllable_agent": (CA, False),
    "metamotivo-pixels": (MM, True),
    "min-target-pixels": (dict(fb_target_agg="min"), True),
}


@pytest.mark.parametrize("case", list(CASES))
@pytest.mark.parametrize("updates", [1, 4])
def test_population_equals_reference_member_by_member(case, updates):
    """Members with different seeds, gammas, learning rates and data (k acts only through the
    data): every parameter, target parameter and logged loss of every member equals the
    reference's after 1 and after 4 updates, to float32 round-off (the reference runs
    separate nn.Linear layers and torch.optim.Adam, fb_core batched layers and its own Adam)."""
    conv, pixels = CASES[case]
    agent = _population(conv, pixels)
    refs = [_reference(agent, g, conv) for g in range(agent.G)]
    N = 10 if pixels else 24
    active = torch.ones(agent.G, dtype=torch.bool)
    for step in range(updates):
        obs, action, nxt, noise = _batch(agent, N, step)
        metrics, active = agent.update(obs, action, nxt, noise, active)
        assert active.all()
        for g, ref in enumerate(refs):
            out = ref.update(obs[g], action[g], nxt[g], _member_noise(noise, g))
            for key in (
                "loss_fb",
                "fb_offdiag",
                "fb_diag",
                "loss_orth",
                "orth_error",
                "loss_actor",
                "train_mean_abs_q",
            ):
                assert float(metrics[key][g]) == pytest.approx(out[key], rel=2e-4, abs=2e-4), (key, g, step)
    for g, ref in enumerate(refs):
        assert_member_equal(ref, agent, g, atol=2e-5 * updates)


@pytest.mark.parametrize("ca", [False, True], ids=["metamotivo", "controllable_agent"])
def test_trainer_members_with_different_k_equal_reference(tmp_path, ca):
    """Inside the trainer (its own data collection, replay sampling and noise), members with
    k = 1 and k = 10, different seeds, gammas and learning rates: the reference fed the
    batches and noise the trainer hands to `FBAgent.update` ends with the same parameters."""
    from fb_core.train.trainer import PopulationTrainer

    small = dict(
        steps=3,
        warmup_steps=30,
        eval_interval=3,
        checkpoint_interval=3,
        batch_size=16,
        eval_episodes=2,
        diag_batch=16,
        hidden=16,
        d=6,
        rbf_per_axis=5,
        **(CA_CONFIG if ca else {}),
    )
    cfgs = [
        make_config("reduced", k=1, gamma=0.95, seed=0, lr_f=1e-3, **small),
        make_config("reduced", k=10, gamma=0.99, seed=4, lr_b=1e-3, lr_actor=2e-3, **small),
    ]
    trainer = PopulationTrainer(cfgs, [tmp_path / "a", tmp_path / "b"], log=lambda *a: None)
    agent, real, refs = trainer.agent, trainer.agent.update, []
    conv = CA if ca else MM

    def spy(obs, action, nxt, noise, active):
        if not refs:
            refs.extend(_reference(agent, g, conv, c.gamma, (c.lr_f, c.lr_b, c.lr_actor)) for g, c in enumerate(cfgs))
        for g, ref in enumerate(refs):
            ref.update(obs[g], action[g], nxt[g], _member_noise(noise, g))
        return real(obs, action, nxt, noise, active)

    agent.update = spy
    for _ in range(cfgs[0].warmup_steps + cfgs[0].steps):
        trainer.collect()
        if trainer.agent_step > cfgs[0].warmup_steps:
            trainer.update()
    assert trainer.step == 3 and len(refs) == 2
    for g, ref in enumerate(refs):
        assert_member_equal(ref, agent, g, atol=1e-4)


def test_the_action_clamp_passes_the_gradient():
    """mu + noise beyond the box: the straight-through clamp (both references) keeps d a / d mu
    = 1 and clamps the value to 1 - 1e-6."""
    mu = torch.tensor([0.95, -0.95, 0.1], requires_grad=True)
    eps = torch.tensor([1.0, -1.0, 1.0])  # 0.2 noise: beyond +-1 for the first two
    a = noisy_action(mu, eps, 0.2, 0.3)
    torch.testing.assert_close(a.detach(), torch.tensor([1 - 1e-6, -1 + 1e-6, 0.3]))
    (g,) = torch.autograd.grad(a.sum(), [mu])
    assert g.tolist() == [1.0, 1.0, 1.0]
    # acting noise: unclipped (clip None) vs clipped at 0.3
    big = torch.tensor([5.0, 5.0, -5.0])
    assert noisy_action(torch.zeros(3), big, 0.2, None).tolist() == pytest.approx([1 - 1e-6, 1 - 1e-6, -1 + 1e-6])
    assert noisy_action(torch.zeros(3), big, 0.2, 0.3).tolist() == pytest.approx([0.3, 0.3, -0.3])


def test_one_actor_step_raises_q_on_its_batch():
    """With F and B frozen (learning rate 0), one update raises the actor's objective on its
    batch: mean_i min_k F_k(s_i, mu(s_i, z_i), z_i) . z_i with the deterministic action, and
    the noisy-action loss that it minimised (same noise) falls. z = proj(normal) (no buffer z)."""
    shape = NetShape(obs_dim=7, d=6, hidden=16, ensemble=2)
    gens = [torch.Generator().manual_seed(s) for s in (1, 2)]
    agent = FBAgent(
        shape,
        AgentHParams(z_buffer_ratio=0.0),
        gens,
        gamma=0.95,
        lr_f=0.0,
        lr_b=0.0,
        lr_actor=1e-3,
        divergence_bound=1e9,
    )
    obs, action, nxt, noise = _batch(agent, 64, 0)
    z = proj(noise["z_normal"])
    from fb_core.fb.networks import actor_mean, forward_net, q_value

    def q_det():
        p = agent.params
        return q_value(forward_net(p["F"], obs, actor_mean(p["actor"], obs, z), z), z, "min").mean(1)

    with torch.no_grad():
        before = q_det()
    F_before = agent.params["F"]["F.out.w"].detach().clone()
    metrics, _ = agent.update(obs, action, nxt, noise, torch.ones(2, dtype=torch.bool))
    assert torch.equal(agent.params["F"]["F.out.w"], F_before)  # F did not move
    with torch.no_grad():
        after = q_det()
        p = agent.params
        a = noisy_action(actor_mean(p["actor"], obs, z), noise["eps_actor"], 0.2, 0.3)
        loss_after = -q_value(forward_net(p["F"], obs, a, z), z, "min").mean(1)
    assert (after > before).all(), (before, after)
    assert (loss_after < metrics["loss_actor"]).all()


def test_targets_move_by_exactly_tau():
    """After an update, target' = target + tau (online' - target) for every parameter of F
    and B (Polyak averaging with the online parameters after their step), per member."""
    agent = _population(MM, tau=0.05)
    old = {grp: {n: t.clone() for n, t in v.items()} for grp, v in agent.target.items()}
    obs, action, nxt, noise = _batch(agent, 16, 0)
    agent.update(obs, action, nxt, noise, torch.ones(agent.G, dtype=torch.bool))
    for grp in ("F", "B"):
        for n, t in agent.target[grp].items():
            online = agent.params[grp][n].detach()
            torch.testing.assert_close(t, old[grp][n] + 0.05 * (online - old[grp][n]), atol=1e-7, rtol=0)
            if n.endswith(".w"):
                assert not torch.equal(t, online)


def test_diagonal_fast_path_equals_full_matrix_path():
    """fb_loss with the diagonals given (F_i . B_i, what the agent passes) equals fb_loss
    reading them off M and T, in value and in gradient."""
    from fb_core.fb.losses import fb_loss, measure, measure_diag

    gen = torch.Generator().manual_seed(0)
    F = torch.randn(3, 2, 12, 5, generator=gen, requires_grad=True)
    B = torch.randn(3, 12, 5, generator=gen, requires_grad=True)
    T = torch.randn(3, 12, 12, generator=gen)
    disc = torch.rand(3, 12, generator=gen)
    fast = fb_loss(measure(F, B), T, disc, measure_diag(F, B), T.diagonal(dim1=-2, dim2=-1).clone())
    M = measure(F, B)
    full = fb_loss(M, T, disc)
    for a, b in zip(fast, full):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-5)
    g_fast = torch.autograd.grad(fast[0].sum(), [F, B])
    g_full = torch.autograd.grad(full[0].sum(), [F, B], retain_graph=True)
    for a, b in zip(g_fast, g_full):
        torch.testing.assert_close(a, b, rtol=1e-5, atol=1e-6)
    # the full path against an explicit masked sum (the references' form)
    off = 1 - torch.eye(12)
    ref = sum(
        0.5 * ((M[:, k] - disc[:, :, None] * T) ** 2 * off).sum((1, 2)) / off.sum()
        - M[:, k].diagonal(dim1=-2, dim2=-1).mean(-1)
        for k in range(2)
    )
    torch.testing.assert_close(full[0], ref, rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("conv", [MM, CA], ids=["metamotivo", "controllable_agent"])
def test_init_gains(conv):
    """Orthogonal init: F's weights have all singular values equal to the gain (Meta Motivo:
    sqrt(2) for its ensemble layers; controllable_agent 1), B's and the actor's 1, conv kernels
    (as (c_out, c_in * 9) matrices) the conv gain sqrt(2); biases 0."""
    cfg = make_config("reduced", **({} if conv is MM else CA_CONFIG))
    hp = agent_hparams(cfg)
    assert hp.f_init_gain == INIT_GAINS[cfg.f_init_gain] and hp.conv_init_gain == INIT_GAINS[cfg.conv_init_gain]
    shape = NetShape(obs_dim=0, d=6, hidden=16, ensemble=2, pixels=True, pixel_size=20, cnn_channels=3)
    agent = FBAgent(
        shape,
        hp,
        [torch.Generator().manual_seed(0)],
        gamma=0.9,
        lr_f=1e-3,
        lr_b=1e-3,
        lr_actor=1e-3,
        divergence_bound=1e9,
    )
    gains = {"F": hp.f_init_gain, "B": 1.0, "actor": 1.0, "enc": hp.conv_init_gain}
    for grp, views in agent.params.items():
        for n, t in views.items():
            if n.endswith(".b") and not n.endswith("ln.b"):
                assert torch.all(t == 0)
            if n.endswith(".w"):
                for k in range(t.shape[1]):
                    w = t[0, k].reshape(t.shape[2], -1)
                    sv = torch.linalg.svdvals(w)
                    torch.testing.assert_close(sv, torch.full_like(sv, gains[grp]), atol=1e-5, rtol=1e-5)
    if conv is MM:
        assert math.isclose(gains["F"], math.sqrt(2))


def test_evaluation_acts_with_goal_inference(tmp_path, monkeypatch):
    """The evaluation policy is mu(s, z) with z = proj(B(goal)) of each episode's goal
    (recomputed here with the reference's proj from the member's B): the actions the trainer's
    batched evaluation asks for equal the reference computation, member by member."""
    import fb_core.train.trainer as tr
    from fb_core.fb.networks import actor_mean, backward_net

    cfg = make_config(
        "reduced",
        steps=2,
        warmup_steps=20,
        eval_interval=2,
        checkpoint_interval=2,
        eval_episodes=6,
        batch_size=16,
        diag_batch=16,
    )
    cfgs = [
        cfg,
        make_config(
            "reduced",
            **{
                **{
                    k: getattr(cfg, k)
                    for k in (
                        "steps",
                        "warmup_steps",
                        "eval_interval",
                        "checkpoint_interval",
                        "eval_episodes",
                        "batch_size",
                        "diag_batch",
                    )
                },
                "seed": 3,
                "k": 1,
            },
        ),
    ]
    trainer = tr.PopulationTrainer(cfgs, [tmp_path / "a", tmp_path / "b"], log=lambda *a: None)
    for _ in range(25):
        trainer.collect()
    captured = {}
    name = "run_episodes_device"
    real = getattr(tr, name)

    def spy(env, ks, max_steps, starts, goals, policy, *rest):
        captured.update(starts=starts, goals=goals, policy=policy)
        return real(env, ks, 5, starts, goals, policy, *rest)

    monkeypatch.setattr(tr, name, spy)
    trainer.evaluate()
    goals = captured["goals"]  # (E, 2)
    obs = captured["starts"].expand(2, -1, -1)  # (G, E, 2)
    acts = captured["policy"](0, obs, torch.ones(2, dtype=torch.bool))
    p = trainer.agent.params
    for g in range(2):
        feat_goal = trainer.feat(goals)[None]  # (1, E, o)
        raw = backward_net({n: t[g : g + 1] for n, t in p["B"].items()}, feat_goal)
        z = proj(raw)  # reference projection of B(goal)
        mu = actor_mean({n: t[g : g + 1] for n, t in p["actor"].items()}, trainer.feat(obs[g])[None], z)
        torch.testing.assert_close(acts[g], mu[0], atol=1e-6, rtol=1e-5)


def test_evaluation_success_on_episodes_with_known_outcome():
    """Start at a cell centre, goal at the next cell of the same room (4 units away, goal
    radius 1): a policy heading for the goal succeeds in every episode, a zero action in none,
    and a mix by episode gives exactly the share of heading episodes, for k = 1 and k = 10."""
    from fb_core.train.evaluation import run_episodes

    starts = torch.tensor([[0.0, 0.0], [4.0, 0.0], [0.0, 4.0], [4.0, 4.0]])
    goals = torch.tensor([[4.0, 0.0], [8.0, 0.0], [4.0, 4.0], [0.0, 4.0]])
    heading = torch.tensor([True, True, False, True])

    def policy(mask):
        def act(t, obs, running):
            a = ((goals - obs) / 4.0).clamp(-1, 1)
            return torch.where(mask[None, :, None], a, torch.zeros_like(a))

        return act

    for mask, expected in (
        (torch.ones(4, dtype=torch.bool), 1.0),
        (torch.zeros(4, dtype=torch.bool), 0.0),
        (heading, 0.75),
    ):
        out = run_episodes("four-rooms", [1, 10], 1000, starts, goals, policy(mask))
        assert out["success"].float().mean(1).tolist() == [expected, expected]
        assert torch.equal(out["success"][0], mask) and torch.equal(out["success"][1], mask)
        assert torch.equal(out["ret"], out["success"].float())  # sparse reward: return = success
