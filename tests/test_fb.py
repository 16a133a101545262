"""FB agent: batched layers, losses, batched Adam, member independence, divergence, and the
tabular check against the exact SR (fb_core/fb/tabular.py)."""

import numpy as np
import pytest
import torch

from fb_core.fb.agent import AgentHParams, FBAgent
from fb_core.fb.layers import ParamSpec, linear
from fb_core.fb.losses import fb_loss, orth_loss
from fb_core.fb.networks import NetShape


pytestmark = pytest.mark.usefixtures("torch_one_thread")


def test_batched_linear_matches_per_network():
    spec = ParamSpec()
    spec.linear("l", 5, 3, copies=2)
    gens = [torch.Generator().manual_seed(s) for s in range(3)]
    flat = spec.init(gens)
    p = spec.views(flat)
    x = torch.randn(3, 2, 7, 5)  # (G, K, N, in)
    y = linear(p, "l", x)
    for g in range(3):
        for k in range(2):
            w, b = p["l.w"][g, k], p["l.b"][g, k]
            torch.testing.assert_close(y[g, k], x[g, k] @ w + b)
            # orthogonal init: W^T W = I (in >= out), bias zero
            torch.testing.assert_close(w.T @ w, torch.eye(3), atol=1e-5, rtol=0)
            assert torch.all(b == 0)
    # a member's init depends only on its own generator
    flat1 = spec.init([torch.Generator().manual_seed(1)])
    assert torch.equal(flat1[0], flat[1])


def test_fb_loss_and_orth_loss_match_loops():
    G, K, N, d = 2, 2, 6, 3
    M = torch.randn(G, K, N, N)
    T = torch.randn(G, N, N)
    disc = torch.full((G, N), 0.9)
    loss, off, diag = fb_loss(M, T, disc)
    for g in range(G):
        tot = 0.0
        for k in range(K):
            o = sum((M[g, k, i, j] - 0.9 * T[g, i, j]) ** 2 for i in range(N) for j in range(N) if i != j) / (
                N * (N - 1)
            )
            tot += 0.5 * o - M[g, k].diagonal().mean()
        assert float(loss[g]) == pytest.approx(float(tot), rel=1e-5)
    B = torch.randn(G, N, d)
    C = B[0] @ B[0].T
    off = sum(C[i, j] ** 2 for i in range(N) for j in range(N) if i != j) / (N * (N - 1))
    ref = off - 2 * C.diagonal().mean()  # controllable_agent's form
    lo, err = orth_loss(B, "controllable_agent")
    assert float(lo[0]) == pytest.approx(float(ref), rel=1e-5)
    # err = (off - 2 diag) + d cancels to about 0.04 here: compare at the size of the terms' rounding
    assert float(err[0]) == pytest.approx(float(ref) + d, abs=1e-5)
    lo_mm, err_mm = orth_loss(B, "metamotivo")  # Meta Motivo's: 1/2 offdiag - diag
    assert float(lo_mm[0]) == pytest.approx(float(0.5 * off - C.diagonal().mean()), rel=1e-5)
    assert torch.equal(err_mm, err)  # orth_error does not depend on the form


def _agent(seeds, gammas, lrs, bound=1e5, **hp):
    shape = NetShape(obs_dim=9, d=4, hidden=8, ensemble=2)
    gens = [torch.Generator().manual_seed(s) for s in seeds]
    return FBAgent(
        shape, AgentHParams(**hp), gens, gamma=gammas, lr_f=lrs, lr_b=lrs, lr_actor=lrs, divergence_bound=bound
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


def test_member_alone_equals_member_in_population():
    """Member 1 (seed 7, gamma 0.9, lr 1e-3) trained alone and inside a population of 3
    with other gammas/lrs: bit-for-bit equal parameters on CPU."""
    pop = _agent([3, 7, 11], [0.99, 0.9, 0.95], [1e-4, 1e-3, 3e-4])
    alone = _agent([7], [0.9], [1e-3])
    act3, act1 = torch.ones(3, dtype=torch.bool), torch.ones(1, dtype=torch.bool)
    for step in range(4):
        obs, a, nxt, noise = _batch(3, 16, step, pop)
        m3, act3 = pop.update(obs, a, nxt, noise, act3)
        m1, act1 = alone.update(obs[1:2], a[1:2], nxt[1:2], {k: v[1:2] for k, v in noise.items()}, act1)
        assert torch.equal(m3["loss_fb"][1:2], m1["loss_fb"])
    for g in pop.model.flat:
        assert torch.equal(pop.model.flat[g][1], alone.model.flat[g][0]), g
        assert torch.equal(
            pop.target_flat.get(g, pop.model.flat[g])[1], alone.target_flat.get(g, alone.model.flat[g])[0]
        )


def test_divergence_freezes_member():
    """A member over its |Q| bound: |Q| is known only after F's step, so F and B take that
    step, the actor and the targets do not; every later update leaves the member unchanged."""
    agent = _agent([0, 1], [0.95, 0.95], [1e-3, 1e-3], bound=1e5)
    agent.bound[1] = 1e-9  # member 1's |Q| is above this at once
    before = {g: t.detach().clone() for g, t in agent.model.flat.items()}
    target_before = {g: t.clone() for g, t in agent.target_flat.items()}
    obs, a, nxt, noise = _batch(2, 16, 0, agent)
    _, active = agent.update(obs, a, nxt, noise, torch.ones(2, dtype=torch.bool))
    assert active.tolist() == [True, False]
    for g, t in agent.model.flat.items():
        stepped = g != "actor"
        assert torch.equal(t[1], before[g][1]) != stepped, g  # frozen (or F / B stepped once)
        assert not torch.equal(t[0], before[g][0])  # trained
    for g, t in agent.target_flat.items():
        assert torch.equal(t[1], target_before[g][1])
    after_first = {g: t.detach().clone() for g, t in agent.model.flat.items()}
    obs, a, nxt, noise = _batch(2, 16, 1, agent)
    _, active = agent.update(obs, a, nxt, noise, active)
    for g, t in agent.model.flat.items():
        assert torch.equal(t[1], after_first[g][1])  # frozen from then on
    # a non-finite loss also stops a member
    obs[0, 0, 0] = float("nan")
    _, active = agent.update(obs, a, nxt, noise, active)
    assert active.tolist() == [False, False]


def test_fb_approaches_best_rank_d_approximation_of_exact_sr():
    """Tabular FB on sampled transitions of the Four-Rooms grid (resolution 1, slip 0.1,
    uniform policy, gamma 0.9, 160 state-action pairs), d = 16: the realisation error
    ||F B^T diag(rho) - M||_2 - sigma_17(M) is below 8 % of ||M||_2 (measured: about 2-3 %;
    an untrained model is at about 100 %)."""
    from fb_core.discrete import (
        make_grid_mdp,
        policy_transition,
        repeat_transitions,
        successor_representation,
        uniform_policy,
    )
    from fb_core.fb.tabular import realisation_error, train_tabular_fb

    mdp = make_grid_mdp("four-rooms", resolution=1, slip=0.1)
    Pt = policy_transition(repeat_transitions(mdp.P, 1), uniform_policy(mdp))
    gamma, d = 0.9, 16
    M = successor_representation(Pt, gamma)
    res = train_tabular_fb(Pt, gamma, d, steps=1000, batch=512, lr=2e-2, seed=0)
    err = realisation_error(res.M_hat, M, d)
    assert err["norm_M"] == pytest.approx(1 / (1 - gamma), rel=1e-6)  # row-stochastic chain
    assert err["realisation_error"] >= -1e-6  # Eckart-Young: never below sigma_{d+1}
    assert err["relative"] < 0.08, err
    zero = realisation_error(np.zeros_like(M), M, d)
    assert zero["relative"] > 0.7


def test_pixel_encoder_update_and_random_shift():
    from fb_core.train.trainer import random_shift

    shape = NetShape(obs_dim=0, d=4, hidden=8, ensemble=2, pixels=True, pixel_size=16, cnn_channels=4)
    assert shape.feat_dim == 4 * 1 * 1
    gens = [torch.Generator().manual_seed(s) for s in range(2)]
    agent = FBAgent(shape, AgentHParams(), gens, gamma=0.95, lr_f=1e-3, lr_b=1e-3, lr_actor=1e-3, divergence_bound=1e5)
    g = torch.Generator().manual_seed(0)
    img = torch.randint(0, 256, (2 * 8, 16, 16, 3), generator=g, dtype=torch.uint8)
    shifted = random_shift(img, torch.rand(16, 2, generator=g), pad=2)
    assert shifted.shape == (16, 16, 16, 3)
    centre = random_shift(img, torch.full((16, 2), 0.5), pad=2)  # offset 2 = no shift
    assert torch.equal(centre, img.float())
    obs = shifted.reshape(2, 8, 16, 16, 3)
    nn_, nu = agent.noise_sizes(8)
    noise = agent.split_noise(torch.randn(2, nn_, generator=g), torch.rand(2, nu, generator=g), 8)
    enc0 = agent.model.flat["enc"].detach().clone()
    m, active = agent.update(obs, torch.zeros(2, 8, 2), obs, noise, torch.ones(2, dtype=torch.bool))
    assert active.all() and torch.isfinite(m["loss_fb"]).all()
    assert not torch.equal(agent.model.flat["enc"], enc0)  # the FB loss trains the encoder


def test_spectral_metrics_of_rank_one_and_identity():
    from fb_core.train.diagnostics import spectral_metrics

    gamma = torch.tensor([0.9, 0.9])
    M = torch.stack([torch.zeros(6, 6), 50.0 * torch.eye(6)])  # rows: uniform softmax (rank 1) / one-hot (identity)
    out = spectral_metrics(M, gamma)
    assert float(out["stable_rank"][0]) == pytest.approx(1.0, abs=1e-6)
    assert float(out["spectral_entropy"][0]) == pytest.approx(0.0, abs=1e-6)
    assert float(out["stable_rank"][1]) == pytest.approx(6.0, rel=1e-4)
    assert float(out["spectral_entropy"][1]) == pytest.approx(1.0, rel=1e-4)


def test_chunked_update_changes_no_number():
    whole = _agent([3, 7, 11], [0.99, 0.9, 0.95], [1e-4, 1e-3, 3e-4])
    chunked = _agent([3, 7, 11], [0.99, 0.9, 0.95], [1e-4, 1e-3, 3e-4])
    chunked.chunks = lambda N: [slice(0, 2), slice(2, 3)]  # chunks of 2 and 1 members
    act_w, act_c = torch.ones(3, dtype=torch.bool), torch.ones(3, dtype=torch.bool)
    for step in range(3):
        obs, a, nxt, noise = _batch(3, 16, step, whole)
        mw, act_w = whole.update(obs, a, nxt, noise, act_w)
        mc, act_c = chunked.update(obs, a, nxt, noise, act_c)
        for k in mw:
            assert torch.equal(mw[k], mc[k]), k
    for g in whole.model.flat:
        assert torch.equal(whole.model.flat[g], chunked.model.flat[g])
        assert torch.equal(whole.opt[g].m, chunked.opt[g].m)


def test_member_products_do_not_depend_on_the_batch_around_them():
    """MKL rounds a member's product by where its output block lies (a (1 x 64) @ (64 x 50)
    product of an odd member differs from the member alone, torch.baddbmm); layers.bmm gives
    every member its alone bits, forward and backward (tests/test_train.py trains whole runs)."""
    from fb_core.fb.layers import bmm

    g = torch.Generator().manual_seed(0)
    for M, K, N in ((1, 64, 50), (3, 64, 50), (50, 64, 50), (256, 64, 50)):
        a = torch.randn(8, M, K, generator=g).requires_grad_()
        w = torch.randn(8, K, N, generator=g).requires_grad_()
        c = torch.randn(8, 1, N, generator=g).requires_grad_()
        y = bmm(a, w, c)
        ga, gw, gc = torch.autograd.grad(y.square().sum(), [a, w, c])
        for j in range(8):
            aj, wj, cj = (t[j : j + 1].detach().clone().requires_grad_() for t in (a, w, c))
            yj = bmm(aj, wj, cj)
            assert torch.equal(yj, y[j : j + 1]), (M, K, N, j)
            for x, xj in zip((ga, gw, gc), torch.autograd.grad(yj.square().sum(), [aj, wj, cj])):
                assert torch.equal(x[j : j + 1], xj), (M, K, N, j)


def test_gram_losses_equal_the_dense_ones_within_rounding():
    """fb_loss_gram / orth_loss_gram (the 'mean' target's path) against fb_loss / orth_loss on
    the N x N matrices (the 'min' target's path): values and gradients within fp32 rounding."""
    from fb_core.fb.losses import fb_loss_gram, measure, measure_diag, orth_loss_gram

    g = torch.Generator().manual_seed(1)
    G, K, N, d = 3, 2, 64, 10
    F = torch.randn(G, K, N, d, generator=g).requires_grad_()
    B = torch.randn(G, N, d, generator=g).requires_grad_()
    Ft, Bt = torch.randn(G, N, d, generator=g), torch.randn(G, N, d, generator=g)
    disc = torch.rand(G, N, generator=g)
    T, Td = measure(Ft[:, None], Bt)[:, 0], measure_diag(Ft[:, None], Bt)[:, 0]
    M = measure(F, B)
    dense = fb_loss(M, T, disc, measure_diag(F, B), Td) + (M.mean(dim=(1, 2, 3)),)
    gram = fb_loss_gram(F, B, Ft, Bt, disc)
    for a, b in zip(dense, gram):
        torch.testing.assert_close(b, a, rtol=1e-5, atol=1e-5)
    for form in ("metamotivo", "controllable_agent"):
        for a, b in zip(orth_loss(B, form), orth_loss_gram(B, form)):
            torch.testing.assert_close(b, a, rtol=1e-5, atol=1e-4)
    g_dense = torch.autograd.grad(dense[0].sum() + orth_loss(B)[0].sum(), [F, B])
    g_gram = torch.autograd.grad(gram[0].sum() + orth_loss_gram(B)[0].sum(), [F, B])
    for a, b in zip(g_dense, g_gram):
        torch.testing.assert_close(b, a, rtol=1e-4, atol=1e-6)


def test_tanh_and_layernorm_close_to_torch():
    from fb_core.fb.layers import layernorm, tanh

    x = (torch.randn(4096, generator=torch.Generator().manual_seed(2)) * 3).requires_grad_()
    y = tanh(x)
    assert (y - torch.tanh(x)).abs().max() <= 2.5e-7 and y.abs().max() <= 1
    (gx,) = torch.autograd.grad(y.sum(), [x])
    torch.testing.assert_close(gx, 1 - torch.tanh(x).detach() ** 2, rtol=0, atol=1e-6)
    p = {"n.g": torch.rand(1, 1, 1, 8) + 0.5, "n.b": torch.randn(1, 1, 1, 8)}
    h = torch.randn(1, 1, 5, 8)
    ref = torch.nn.functional.layer_norm(h, (8,)) * p["n.g"] + p["n.b"]
    torch.testing.assert_close(layernorm(p, "n", h), ref, rtol=1e-6, atol=1e-6)


def test_bf16_update_stays_close_to_fp32_over_a_few_updates():
    """precision 'bf16' (bf16 products, fp32 everything else) against 'fp32' from the same
    initial weights at tiny sizes: the bf16 products really are bf16 (not equal to fp32, equal
    to bf16 operands multiplied and rounded to bf16 within rounding); the first update's
    gradients within 10 % of fp32's in norm for every member and group (measured 0.4-6 %: the
    actor's, through F and Q, the least precise); over 4 updates the losses within 3 %."""
    from fb_core.fb.layers import bmm, round_bf16

    g = torch.Generator().manual_seed(3)
    a, b = torch.randn(2, 16, 32, generator=g), torch.randn(2, 32, 8, generator=g)
    y16 = bmm(a, b, precision="bf16")
    assert not torch.equal(y16, bmm(a, b))
    torch.testing.assert_close(y16, round_bf16(round_bf16(a) @ round_bf16(b)), rtol=1e-2, atol=1e-2)
    fp, bf = (_agent([0, 1], [0.95, 0.9], [1e-3, 3e-3], precision=p) for p in ("fp32", "bf16"))
    obs, action, nxt, noise = _batch(2, 32, 0, fp)
    grads = {}
    for name, ag in (("fp32", fp), ("bf16", bf)):
        _, _, gr, feat, z = ag.fb_grads({g: ag.leaves(g) for g in ("F", "B")}, slice(None), obs, action, nxt, noise)
        grads[name] = {
            "F": gr[0],
            "B": gr[1],
            "actor": ag.actor_grad(ag.leaves("actor"), feat, z, noise["eps_actor"])[2],
        }
    for k, g32 in grads["fp32"].items():
        assert ((grads["bf16"][k] - g32).norm(dim=1) <= 0.1 * g32.norm(dim=1)).all(), k
    act = torch.ones(2, dtype=torch.bool)
    for step in range(4):
        batch = _batch(2, 32, step, fp)
        m32, _ = fp.update(*batch, act)
        m16, _ = bf.update(*batch, act)
        for k in ("loss_fb", "loss_orth", "loss_actor"):
            torch.testing.assert_close(m16[k], m32[k], rtol=3e-2, atol=3e-2)
