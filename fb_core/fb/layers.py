"""Batched ("parallel") layers for a population of G agents, each with K copies of a network
(the forward ensemble; K = 1 for B and the actor).

Every parameter has the leading dimensions (G, K): a linear weight is (G, K, in, out), its
bias (G, K, 1, out), applied with one `baddbmm` over the G * K flattened networks. The
parameters of one network group (F, B, actor, encoder) live in one flat (G, P) tensor; the
named (G, K, ...) tensors are views into it. Layers are
functions of a parameter dict, so the trainer can detach, copy (targets), optimise (one Adam
over the population with per-member learning rates) and save them as plain tensors.

Initialisation (reference: orthogonal weights, zero biases, LayerNorm weight 1, bias 0) draws
from one `torch.Generator` per member, in a fixed order, so a member's initial weights do not
depend on the population it is trained in.
"""

from __future__ import annotations

import torch
import torch.nn.functional as nnf


class ParamSpec:
    """An ordered list of parameter shapes (without the leading (G, K)) and their init."""

    def __init__(self):
        self.entries: list[tuple[str, tuple[int, ...], str, int]] = []  # (name, shape, kind, K)

    def linear(self, name: str, fan_in: int, fan_out: int, copies: int = 1) -> None:
        self.entries.append((f"{name}.w", (fan_in, fan_out), "orthogonal", copies))
        self.entries.append((f"{name}.b", (1, fan_out), "zeros", copies))

    def layernorm(self, name: str, width: int, copies: int = 1) -> None:
        self.entries.append((f"{name}.g", (1, width), "ones", copies))
        self.entries.append((f"{name}.b", (1, width), "zeros", copies))

    def conv(self, name: str, c_in: int, c_out: int, ksize: int, copies: int = 1) -> None:
        self.entries.append((f"{name}.w", (c_out, c_in, ksize, ksize), "orthogonal_conv", copies))
        self.entries.append((f"{name}.b", (c_out,), "zeros", copies))

    def numel(self) -> int:
        """P: the number of parameters of one member (all K copies)."""
        total = 0
        for _, shape, _, K in self.entries:
            n = K
            for x in shape:
                n *= x
            total += n
        return total

    def views(self, flat: torch.Tensor) -> dict[str, torch.Tensor]:
        """flat (G, P) -> name -> (G, K, *shape) views into it (differentiable)."""
        G = flat.shape[0]
        out, off = {}, 0
        for name, shape, _, K in self.entries:
            n = K
            for x in shape:
                n *= x
            out[name] = flat[:, off: off + n].view(G, K, *shape)
            off += n
        return out

    def init(self, generators: list[torch.Generator], device="cpu") -> torch.Tensor:
        """Parameters of len(generators) members as one flat (G, P) float32 tensor (one
        optimiser step and one target update are then a few elementwise ops)."""
        G = len(generators)
        flat = torch.empty(G, self.numel())
        views = self.views(flat)
        for g, gen in enumerate(generators):
            for name, shape, kind, K in self.entries:
                for k in range(K):
                    t = views[name][g, k]
                    if kind == "zeros":
                        t.zero_()
                    elif kind == "ones":
                        t.fill_(1.0)
                    elif kind == "orthogonal":  # weight stored (in, out) = nn.Linear's weight.T
                        w = torch.empty(shape[1], shape[0])
                        torch.nn.init.orthogonal_(w, generator=gen)
                        t.copy_(w.T)
                    elif kind == "orthogonal_conv":
                        w = torch.empty(shape)
                        torch.nn.init.orthogonal_(w, generator=gen)
                        t.copy_(w)
                    else:  # pragma: no cover
                        raise ValueError(kind)
        return flat.to(device)


def expand_k(x: torch.Tensor, K: int) -> torch.Tensor:
    """(G, N, f) -> (G, K, N, f) (a view)."""
    return x.unsqueeze(1).expand(x.shape[0], K, *x.shape[1:])


def linear(p: dict, name: str, x: torch.Tensor) -> torch.Tensor:
    """x (G, K, N, in) -> (G, K, N, out) with weight (G, K, in, out), bias (G, K, 1, out)."""
    w, b = p[f"{name}.w"], p[f"{name}.b"]
    G, K, fin, fout = w.shape
    y = torch.baddbmm(b.reshape(G * K, 1, fout), x.reshape(G * K, -1, fin), w.reshape(G * K, fin, fout))
    return y.view(G, K, -1, fout)


def linear_shared(p: dict, name: str, x: torch.Tensor) -> torch.Tensor:
    """The same input for all K copies: x (G, N, in) -> (G, K, N, out) with one (N, in) x
    (in, K * out) product per member (no K-fold copy of the input)."""
    w, b = p[f"{name}.w"], p[f"{name}.b"]
    G, K, fin, fout = w.shape
    if K == 1:
        return linear(p, name, x.unsqueeze(1))
    wk = w.permute(0, 2, 1, 3).reshape(G, fin, K * fout)  # (G, in, K*out)
    bk = b.permute(0, 2, 1, 3).reshape(G, 1, K * fout)  # (G, 1, K*out)
    y = torch.baddbmm(bk, x, wk)  # (G, N, K*out)
    return y.view(G, -1, K, fout).transpose(1, 2)  # (G, K, N, out)


def layernorm(p: dict, name: str, x: torch.Tensor, eps: float = 1e-5) -> torch.Tensor:
    """LayerNorm over the last dim with per-network affine (G, K, 1, h)."""
    return nnf.layer_norm(x, x.shape[-1:], eps=eps) * p[f"{name}.g"] + p[f"{name}.b"]


def conv2d(p: dict, name: str, x: torch.Tensor, stride: int = 1) -> torch.Tensor:
    """Grouped convolution of G * K networks: x (N, G*K*c_in, H, W) -> (N, G*K*c_out, H', W');
    weight (G, K, c_out, c_in, k, k)."""
    w, b = p[f"{name}.w"], p[f"{name}.b"]
    G, K, co, ci, kh, kw = w.shape
    return nnf.conv2d(x, w.reshape(G * K * co, ci, kh, kw), b.reshape(G * K * co), stride=stride, groups=G * K)


def project(x: torch.Tensor) -> torch.Tensor:
    """proj(x) = sqrt(d) x / ||x|| over the last dim (the sqrt(d) sphere)."""
    d = x.shape[-1]
    return x * (d**0.5) / x.norm(dim=-1, keepdim=True).clamp_min(1e-12)
