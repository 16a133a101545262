"""The FB networks (docs/fb-algorithm.md, "Networks") as functions of batched
parameters (fb_core/fb/layers.py). Reading of the paper's "[256, 256]" (h = hidden):

- B(s) -> R^d: Linear(o, h) -> LayerNorm -> tanh -> Linear(h, h) -> ReLU -> Linear(h, d) ->
  proj to the sqrt(d) sphere (two hidden layers of width h).
- F(s, a, z) -> K x R^d: e_sa = Emb(s ++ a), e_sz = Emb(s ++ z), each Linear(., h) ->
  LayerNorm -> tanh -> Linear(h, h/2) -> ReLU; concatenated (width h) -> Linear(h, h) -> ReLU
  -> Linear(h, d). K = `ensemble` copies as batched layers (Meta Motivo duplicates the whole
  network).
- actor(s, z): Emb(s) ++ Emb(s ++ z) (the same embeddings) -> Linear(h, h) -> ReLU ->
  Linear(h, 2) -> tanh gives the mean action.
- pixels: a DrQ-v2-style encoder per member (4 conv layers of `cnn_channels`, 3x3, the first
  with stride 2, ReLU; input x / 255 - 0.5), its flattened output is the observation feature
  o for F, B and the actor; F and B train it, the actor sees it detached.

Tensors: G members, K ensemble copies, N batch rows, o observation features, A = 2 actions.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch

from fb_core.fb.layers import ParamSpec, conv, conv2d, layernorm_tanh, linear, linear_shared, project, tanh

ACTION_DIM = 2


@dataclass(frozen=True)
class NetShape:
    """What fixes the tensor shapes of a population's networks."""

    obs_dim: int  # o: RBF features, or 0 for pixels (derived from the encoder)
    d: int  # embedding dimension
    hidden: int  # h
    ensemble: int  # K
    pixels: bool = False  # image observations through the CNN encoder
    pixel_size: int = 64  # image side
    cnn_channels: int = 32  # channels per conv layer

    @property
    def conv_out_side(self) -> int:
        s = (self.pixel_size - 3) // 2 + 1  # stride-2 3x3 conv, no padding
        return s - 6  # three stride-1 3x3 convs

    @property
    def feat_dim(self) -> int:
        """o, the input width of F, B and the actor."""
        if self.pixels:
            return self.cnn_channels * self.conv_out_side**2
        return self.obs_dim


def _embedding(spec: ParamSpec, name: str, fan_in: int, h: int, copies: int) -> None:
    spec.linear(f"{name}.l0", fan_in, h, copies)
    spec.layernorm(f"{name}.ln", h, copies)
    spec.linear(f"{name}.l1", h, h // 2, copies)


def _embed(p: dict, name: str, x: torch.Tensor, precision: str = "fp32") -> torch.Tensor:
    """x (G, N, in), shared by the K copies -> (G, K, N, h/2)."""
    x = layernorm_tanh(p, f"{name}.ln", linear_shared(p, f"{name}.l0", x, precision))
    return torch.relu(linear(p, f"{name}.l1", x, precision))


def param_specs(shape: NetShape) -> dict[str, ParamSpec]:
    """Parameter specs of the groups 'enc' (pixels only), 'F', 'B', 'actor'."""
    o, h, d, K = shape.feat_dim, shape.hidden, shape.d, shape.ensemble
    specs = {}
    if shape.pixels:
        enc = ParamSpec()
        c = shape.cnn_channels
        enc.conv("E.c0", 3, c, 3)
        for i in range(1, 4):
            enc.conv(f"E.c{i}", c, c, 3)
        specs["enc"] = enc
    F = ParamSpec()
    _embedding(F, "F.sa", o + ACTION_DIM, h, K)
    _embedding(F, "F.sz", o + d, h, K)
    F.linear("F.h0", h, h, K)
    F.linear("F.out", h, d, K)
    specs["F"] = F
    B = ParamSpec()
    B.linear("B.l0", o, h)
    B.layernorm("B.ln", h)
    B.linear("B.l1", h, h)
    B.linear("B.out", h, d)
    specs["B"] = B
    A = ParamSpec()
    _embedding(A, "A.s", o, h, 1)
    _embedding(A, "A.sz", o + d, h, 1)
    A.linear("A.h0", h, h)
    A.linear("A.out", h, ACTION_DIM)
    specs["actor"] = A
    return specs


def init_params(
    shape: NetShape, generators: list[torch.Generator], device="cpu", f_gain: float = 1.0, conv_gain: float = 1.0
) -> dict[str, torch.Tensor]:
    """group -> flat (G, P) parameters. Groups are initialised in a fixed order from each
    member's generator (enc, F, B, actor): orthogonal weights, zero biases, LayerNorm 1 / 0.
    f_gain scales every weight matrix of F (Meta Motivo: its ensemble layers, DenseParallel,
    get the ReLU gain sqrt(2); controllable_agent's nn.Linear gain 1), conv_gain every conv
    kernel of the pixel encoder (controllable_agent / DrQ-v2: sqrt(2)); B and the actor keep
    gain 1 (both references). Scaling after the draw is what torch.nn.init.orthogonal_(gain=)
    does, so the numbers are those of an init with that gain."""
    specs = param_specs(shape)
    flat = {group: spec.init(generators, device) for group, spec in specs.items()}
    for group, gain in (("F", f_gain), ("enc", conv_gain)):
        if group in flat and gain != 1.0:
            views = specs[group].views(flat[group])
            for name, _, kind, _ in specs[group].entries:
                if kind.startswith("orthogonal"):
                    views[name].mul_(gain)
    return flat


def encode_pixels(p: dict, images: torch.Tensor, grouped: bool = False, precision: str = "fp32") -> torch.Tensor:
    """images (G, N, H, W, 3) uint8 (or float in [0, 255]) -> features (G, N, o).

    Default: one convolution chain per member (a member's numbers do not depend on the
    population; grouped convolutions choose different algorithms for different G and differ
    by about 1e-6). grouped=True runs all members as one grouped convolution (faster on GPU)."""
    G, N, H, W, C = images.shape
    x = images.to(torch.float32) / 255.0 - 0.5
    if grouped:
        x = x.permute(1, 0, 4, 2, 3).reshape(N, G * C, H, W)  # (N, G*3, H, W)
        x = torch.relu(conv2d(p, "E.c0", x, stride=2, precision=precision))
        for i in range(1, 4):
            x = torch.relu(conv2d(p, f"E.c{i}", x, precision=precision))
        return x.reshape(N, G, -1).transpose(0, 1)  # (G, N, o)
    x = x.permute(0, 1, 4, 2, 3)  # (G, N, 3, H, W)
    out = []
    for g in range(G):
        h = x[g]  # (N, 3, H, W)
        for i in range(4):
            w, b = p[f"E.c{i}.w"][g, 0], p[f"E.c{i}.b"][g, 0]
            h = torch.relu(conv(h, w, b, stride=2 if i == 0 else 1, precision=precision))
        out.append(h.reshape(N, -1))
    return torch.stack(out)  # (G, N, o)


def backward_net(p: dict, obs: torch.Tensor, precision: str = "fp32") -> torch.Tensor:
    """B: obs (G, N, o) -> (G, N, d) on the sqrt(d) sphere."""
    x = obs.unsqueeze(1)  # (G, 1, N, o)
    x = layernorm_tanh(p, "B.ln", linear(p, "B.l0", x, precision))
    x = torch.relu(linear(p, "B.l1", x, precision))
    return project(linear(p, "B.out", x, precision)).squeeze(1)  # (G, N, d)


def forward_net(p: dict, obs: torch.Tensor, action: torch.Tensor, z: torch.Tensor, precision: str = "fp32"):
    """F: obs (G, N, o), action (G, N, 2), z (G, N, d) -> (G, K, N, d)."""
    sa = torch.cat([obs, action], dim=-1)  # (G, N, o+2)
    e_sz = _embed(p, "F.sz", torch.cat([obs, z], dim=-1), precision)  # (G, K, N, h/2)
    x = torch.cat([_embed(p, "F.sa", sa, precision), e_sz], dim=-1)  # (G, K, N, h)
    x = torch.relu(linear(p, "F.h0", x, precision))
    return linear(p, "F.out", x, precision)  # (G, K, N, d)


def actor_mean(p: dict, obs: torch.Tensor, z: torch.Tensor, precision: str = "fp32") -> torch.Tensor:
    """Deterministic action mu(s, z): obs (G, N, o), z (G, N, d) -> (G, N, 2) in [-1, 1]."""
    sz = torch.cat([obs, z], dim=-1)  # (G, N, o+d)
    x = torch.cat([_embed(p, "A.s", obs, precision), _embed(p, "A.sz", sz, precision)], dim=-1)  # (G, 1, N, h)
    x = torch.relu(linear(p, "A.h0", x, precision))
    return tanh(linear(p, "A.out", x, precision)).squeeze(1)  # (G, N, 2)


#: Straight-through clamp bounds: both references clamp to [-1 + 1e-6, 1 - 1e-6]
#: (TruncatedNormal._clamp, eps = 1e-6, in metamotivo/nn_models.py and controllable_agent's
#: url_benchmark/utils.py).
CLAMP_EPS = 1e-6


def noisy_action(mu: torch.Tensor, eps: torch.Tensor, std: float, clip: float | None) -> torch.Tensor:
    """mu + clip(std * eps, -clip, clip) (clip None: unclipped noise, as both references act),
    kept in the action box. eps is standard normal noise of mu's shape, drawn by the caller
    from member generators.

    The clamp is straight-through (both references' TruncatedNormal): the value is clamp(x,
    -1 + 1e-6, 1 - 1e-6) but the gradient is that of x (x - x.detach() + clamp(x).detach()),
    so a sample that lands outside the box still passes the actor's gradient."""
    noise = std * eps
    if clip is not None:
        noise = noise.clamp(-clip, clip)
    x = mu + noise
    clamped = x.detach().clamp(-1.0 + CLAMP_EPS, 1.0 - CLAMP_EPS)
    return x - x.detach() + clamped


def q_value(F: torch.Tensor, z: torch.Tensor, agg: str = "min") -> torch.Tensor:
    """Q = F . z per ensemble member, aggregated: F (G, K, N, d), z (G, N, d) -> (G, N)."""
    q = (F * z.unsqueeze(1)).sum(-1)  # (G, K, N)
    return q.amin(dim=1) if agg == "min" else q.mean(dim=1)
