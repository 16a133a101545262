"""The FB update's two loss forms (fb_core/fb/losses.py `fb_losses`): the dense one (N x N
matrices, any target aggregate) and the Gram one (d x d products, the mean target) are the same
losses with the same gradients, to fp32 rounding, on every convention: the orthonormality forms
of `ORTH_FORMS`, ensembles of 1 to 3, per-row, constant, zero and unit discounts, state and pixel
features, whole updates of a population. A new loss term goes into the dense form first
(docs/fb-algorithm.md, "Changing the FB update"); the last test shows that this comparison
catches a term added to the dense form alone."""

import pytest
import torch

from fb_core.fb import losses
from fb_core.fb.agent import AgentHParams, FBAgent
from fb_core.fb.losses import FB_TARGET_AGGS, LOSS_FORMS, ORTH_FORMS, FBLosses, fb_losses, loss_form_of
from fb_core.fb.networks import NetShape

pytestmark = pytest.mark.usefixtures("torch_one_thread")

#: fp32 rounding of the two forms (the Gram form's three terms nearly cancel: tests/test_fb.py)
VALUE_TOL, GRAD_TOL = dict(rtol=1e-5, atol=1e-4), dict(rtol=1e-4, atol=1e-5)
DISCOUNTS = ("per-row", "constant", "zero", "one")


def _discount(kind: str, G: int, N: int, gen) -> torch.Tensor:
    return {
        "per-row": lambda: torch.rand(G, N, generator=gen),
        "constant": lambda: torch.full((G, N), 0.99),
        "zero": lambda: torch.zeros(G, N),
        "one": lambda: torch.ones(G, N),
    }[kind]()


def _inputs(K: int, discount: str, G=3, N=48, d=10, seed=1):
    gen = torch.Generator().manual_seed(seed)
    F = torch.randn(G, K, N, d, generator=gen).requires_grad_()
    B = torch.randn(G, N, d, generator=gen).requires_grad_()
    Ft, Bt = torch.randn(G, K, N, d, generator=gen), torch.randn(G, N, d, generator=gen)
    return F, B, Ft, Bt, _discount(discount, G, N, gen)


def assert_forms_agree(F, B, Ft, Bt, discount, orth_form: str, orth_coef: float = 1.0) -> None:
    """The dense and the Gram form of `fb_losses` (mean target): every field of `FBLosses` and
    the gradients of fb + orth_coef * orth for F and B, within fp32 rounding."""
    out, grads = {}, {}
    for form in ("dense", "gram"):
        L = fb_losses(F, B, Ft, Bt, discount, agg="mean", form=form, orth_form=orth_form)
        out[form] = L
        grads[form] = torch.autograd.grad((L.fb + orth_coef * L.orth).sum(), [F, B])
    for name, a, b in zip(FBLosses._fields, out["dense"], out["gram"]):
        torch.testing.assert_close(b, a, **VALUE_TOL, msg=lambda m: f"{name}: {m}")
    for name, a, b in zip("FB", grads["dense"], grads["gram"]):
        torch.testing.assert_close(b, a, **GRAD_TOL, msg=lambda m: f"d/d{name}: {m}")


@pytest.mark.parametrize("orth_form", ORTH_FORMS)
@pytest.mark.parametrize("K", [1, 2, 3])
@pytest.mark.parametrize("discount", DISCOUNTS)
def test_dense_and_gram_losses_and_gradients_agree(orth_form, K, discount):
    assert_forms_agree(*_inputs(K, discount), orth_form, orth_coef=0.5 if K == 3 else 1.0)


def test_auto_is_gram_under_mean_and_dense_under_min_bit_for_bit():
    """'auto' (every run so far) is the Gram form under the mean target and the dense form under
    the min one, to the bit; the min target has no Gram form (it is no product of F and B)."""
    F, B, Ft, Bt, disc = _inputs(2, "per-row")
    for agg, same in (("mean", "gram"), ("min", "dense")):
        assert loss_form_of(agg, "auto") == same
        for orth_form in ORTH_FORMS:
            a = fb_losses(F, B, Ft, Bt, disc, agg=agg, form="auto", orth_form=orth_form)
            b = fb_losses(F, B, Ft, Bt, disc, agg=agg, form=same, orth_form=orth_form)
            assert all(torch.equal(x, y) for x, y in zip(a, b)), (agg, orth_form)
    with pytest.raises(ValueError, match="mean target"):
        AgentHParams(fb_target_agg="min", loss_form="gram")
    assert set(LOSS_FORMS) == {"auto", "dense", "gram"} and set(FB_TARGET_AGGS) == {"mean", "min"}


def test_dense_min_target_is_the_min_over_the_ensemble():
    """The dense form's min target: T = min_k Fbar_k . Bbar, so with two equal target copies the
    min and the mean target give the same losses (the same code path but the aggregate)."""
    F, B, Ft, Bt, disc = _inputs(2, "per-row")
    Ft = Ft[:, :1].expand(-1, 2, -1, -1)
    a = fb_losses(F, B, Ft, Bt, disc, agg="min", form="dense")
    b = fb_losses(F, B, Ft, Bt, disc, agg="mean", form="dense")
    for x, y in zip(a, b):
        torch.testing.assert_close(x, y, rtol=1e-6, atol=1e-6)


def _agent(loss_form: str, pixels: bool, orth_form: str, **hp) -> FBAgent:
    shape = (
        NetShape(obs_dim=0, d=6, hidden=16, ensemble=2, pixels=True, pixel_size=20, cnn_channels=3)
        if pixels
        else NetShape(obs_dim=7, d=6, hidden=16, ensemble=2)
    )
    gens = [torch.Generator().manual_seed(s) for s in (0, 5, 9)]
    return FBAgent(
        shape,
        AgentHParams(loss_form=loss_form, orth_form=orth_form, **hp),
        gens,
        gamma=[0.9, 0.95, 0.99],
        lr_f=1e-3,
        lr_b=5e-4,
        lr_actor=1e-3,
        divergence_bound=1e9,
    )


def _batch(agent: FBAgent, N: int, seed: int):
    G, gen = agent.G, torch.Generator().manual_seed(1000 + seed)
    if agent.shape.pixels:
        side = agent.shape.pixel_size
        obs, nxt = (torch.randint(0, 256, (G, N, side, side, 3), generator=gen, dtype=torch.uint8) for _ in range(2))
    else:
        obs, nxt = torch.rand(G, N, 7, generator=gen), torch.rand(G, N, 7, generator=gen)
    action = torch.rand(G, N, 2, generator=gen) * 2 - 1
    nn_, nu = agent.noise_sizes(N)
    noise = agent.split_noise(torch.randn(G, nn_, generator=gen), torch.rand(G, nu, generator=gen), N)
    return obs, action, nxt, noise


def assert_agents_agree(pixels: bool, orth_form: str, updates: int = 3, **hp) -> None:
    """A population of 3 members (their own gammas) under loss_form 'dense' and 'gram' (mean
    target): the first update's gradients, then every update's metrics and the parameters after
    `updates` updates, within fp32 rounding."""
    dense, gram = (_agent(f, pixels, orth_form, **hp) for f in ("dense", "gram"))
    N = 10 if pixels else 24
    groups = [g for g in dense.model.flat if g != "actor"]
    gd, gg = (a.fb_grads({g: a.leaves(g) for g in groups}, slice(None), *_batch(a, N, 0)) for a in (dense, gram))
    for name, x, y in zip(groups, gd.grads, gg.grads):
        torch.testing.assert_close(y, x, **GRAD_TOL, msg=lambda m: f"gradient of {name}: {m}")
    act_d = act_g = torch.ones(3, dtype=torch.bool)
    for step in range(updates):
        md, act_d = dense.update(*_batch(dense, N, step), act_d)
        mg, act_g = gram.update(*_batch(gram, N, step), act_g)
        for k in md:
            torch.testing.assert_close(mg[k], md[k], rtol=1e-4, atol=1e-4, msg=lambda m: f"{k}, update {step}: {m}")
    for g in dense.model.flat:
        torch.testing.assert_close(gram.model.flat[g], dense.model.flat[g], rtol=1e-4, atol=2e-5 * updates)


@pytest.mark.parametrize("orth_form", ORTH_FORMS)
@pytest.mark.parametrize("pixels", [False, True], ids=["state", "pixels"])
def test_agent_updates_agree_in_both_forms(orth_form, pixels):
    assert_agents_agree(pixels, orth_form, orth_coef=1.0 if orth_form == "metamotivo" else 0.3)


def test_a_term_added_to_the_dense_form_alone_is_caught(monkeypatch):
    """A researcher adds a term to the dense FB loss (here a penalty on the diagonal, standing
    for a mask, per-sample weights or a Huber loss) and forgets the Gram form: both comparisons
    above fail, at the function and at the agent level."""
    dense_fb_loss = losses.fb_loss

    def fb_loss_with_a_term(M, T, discount, M_diag=None, T_diag=None):
        loss, offdiag, diag = dense_fb_loss(M, T, discount, M_diag, T_diag)
        return loss + 0.01 * M_diag.square().mean(dim=-1).sum(dim=1), offdiag, diag

    assert_forms_agree(*_inputs(2, "per-row"), "metamotivo")  # before: equal
    assert_agents_agree(False, "metamotivo", updates=1)
    monkeypatch.setattr(losses, "fb_loss", fb_loss_with_a_term)
    with pytest.raises(AssertionError, match="fb"):
        assert_forms_agree(*_inputs(2, "per-row"), "metamotivo")
    with pytest.raises(AssertionError):
        assert_agents_agree(False, "metamotivo", updates=1)
