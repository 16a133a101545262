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

import contextlib

import torch
import torch.nn.functional as nnf


@contextlib.contextmanager
def one_thread():
    """Run the block with one torch thread (then restore the count). For the LAPACK calls
    (QR of the orthogonal init, SVD and pseudo-inverse of the diagnostics): MKL's QR gives
    other roundings with 1 and 2 threads (measured: orthogonal_ of a 256 x 441 weight differs
    by 2e-7), which made a run's initial weights, and so all its numbers, depend on the
    thread count. The update's own operations (matmuls, reductions, elementwise) give the same
    bits with 1 and 2 threads at the reduced and paper sizes (checked operation by operation;
    tests/test_train.py trains one run at 1 and 2 threads)."""
    old = torch.get_num_threads()
    if old == 1:
        yield
        return
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(old)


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
            out[name] = flat[:, off : off + n].view(G, K, *shape)
            off += n
        return out

    def init(self, generators: list[torch.Generator], device="cpu") -> torch.Tensor:
        """Parameters of len(generators) members as one flat (G, P) float32 tensor (one
        optimiser step and one target update are then a few elementwise ops)."""
        G = len(generators)
        flat = torch.empty(G, self.numel())
        views = self.views(flat)
        with one_thread():  # QR's roundings depend on the thread count
            self._fill(views, generators)
        return flat.to(device)

    def _fill(self, views: dict, generators: list[torch.Generator]) -> None:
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


# ------------------------------------------------------------------ batched matrix products
#: The update's matrix products: 'fp32', or 'bf16' = operands rounded to bfloat16, products
#: accumulated in fp32, the result rounded to bfloat16 and returned as fp32 (what the matrix
#: units compute: AMX / AVX512-BF16 on a CPU, tensor cores on CUDA; elsewhere emulated with
#: the same numbers up to the order of the fp32 accumulation). An explicit `precision`
#: argument of every product (`bmm`, `linear`, `conv` and the networks above them), 'fp32' by
#: default: inference, collection and diagnostics never pass another.
PRECISIONS = ("fp32", "bf16")
#: CPU BLAS (MKL) rounds a member's product differently when its block of the batched output
#: does not start on a 64-byte boundary (measured: (1 x 64) @ (64 x 50) products of the odd
#: members of a population differ from the member alone in the last bit), so a product whose
#: per-member output block is not a multiple of 64 bytes is written into storage padded to it:
#: every member's block then starts where it would alone.
_ALIGN_BYTES = 64


class _Tanh(torch.autograd.Function):
    """tanh(x) = 2 sigmoid(2x) - 1 in three passes (on this project's AVX2 CPU torch.tanh took
    4.4 ns per float32, this 1.7 ns; absolute error at most 2e-7, about 2 ulp of 1), backward
    (1 - y^2) g as torch's."""

    @staticmethod
    def forward(ctx, x):
        y = torch.sigmoid(x * 2.0).mul_(2.0).sub_(1.0)
        ctx.save_for_backward(y)
        return y

    @staticmethod
    def backward(ctx, g):
        (y,) = ctx.saved_tensors
        return torch.ops.aten.tanh_backward(g, y)


def tanh(x: torch.Tensor) -> torch.Tensor:
    """The networks' tanh: `_Tanh` on CPU float32, torch's elsewhere (on CUDA one kernel launch
    instead of four, and CUDA's roundings are not CPU's anyway)."""
    if x.dtype != torch.float32 or x.device.type != "cpu":
        return torch.tanh(x)
    return _Tanh.apply(x)


def has_bf16_units(device) -> bool:
    """Whether bf16 products run on matrix units on `device`: CUDA, or a CPU with AMX or
    AVX512-BF16 (torch.cpu's checks)."""
    dev = torch.device(device)
    if dev.type == "cuda":
        return True
    if dev.type != "cpu":
        return False
    cpu = torch.cpu
    return bool(
        getattr(cpu, "_is_amx_tile_supported", lambda: False)()
        or getattr(cpu, "_is_avx512_bf16_supported", lambda: False)()
    )


def round_bf16(x: torch.Tensor) -> torch.Tensor:
    """x rounded to the nearest bfloat16, as float32 (differentiable: the gradient is rounded too)."""
    return x.to(torch.bfloat16).to(torch.float32)


def _aligned(a: torch.Tensor, N: int) -> bool:
    return a.device.type != "cpu" or (a.shape[1] * N * a.element_size()) % _ALIGN_BYTES == 0


def _bmm_padded(a: torch.Tensor, b: torch.Tensor, bias: torch.Tensor | None) -> torch.Tensor:
    """a (B, M, K) @ b (B, K, N) (+ bias (B, 1, N)) into storage whose member blocks start on
    64-byte boundaries (a (B, M, N) view). No autograd."""
    B, M, _ = a.shape
    N = b.shape[-1]
    per = _ALIGN_BYTES // a.element_size()
    S = -(-(M * N) // per) * per
    out = torch.empty(B, S, dtype=a.dtype, device=a.device)[:, : M * N].view(B, M, N)
    if bias is None:
        torch.bmm(a, b, out=out)
    else:
        torch.baddbmm(bias, a, b, out=out)
    return out


def _aligned_copy(t: torch.Tensor) -> torch.Tensor:
    """t (B, X, Y), row-major within a member, with every member's block on a 64-byte boundary
    (a copy into padded storage where it is not)."""
    per = _ALIGN_BYTES // t.element_size()
    B, X, Y = t.shape
    if t.stride(2) == 1 and t.stride(1) == Y and t.stride(0) % per == 0 and t.storage_offset() % per == 0:
        return t
    S = -(-(X * Y) // per) * per
    out = torch.empty(B, S, dtype=t.dtype, device=t.device)[:, : X * Y].view(B, X, Y)
    out.copy_(t)
    return out


class _PaddedBmm(torch.autograd.Function):
    """`_bmm_padded` with its gradients (padded as well)."""

    @staticmethod
    def forward(ctx, a, b, bias):
        ctx.save_for_backward(a, b)
        ctx.has_bias = bias is not None
        return _bmm_padded(a, b, bias)

    @staticmethod
    def backward(ctx, g):
        a, b = ctx.saved_tensors
        g = _aligned_copy(g)  # the incoming gradient's member blocks are where the padded output's were not
        ga = _bmm_fp(g, b.transpose(1, 2), None) if ctx.needs_input_grad[0] else None
        gb = _bmm_fp(a.transpose(1, 2), g, None) if ctx.needs_input_grad[1] else None
        gbias = g.sum(1, keepdim=True) if ctx.has_bias and ctx.needs_input_grad[2] else None
        return ga, gb, gbias


def _bmm_fp(a: torch.Tensor, b: torch.Tensor, bias: torch.Tensor | None) -> torch.Tensor:
    """The product in a's dtype, member-aligned on CPU."""
    if _aligned(a, b.shape[-1]):
        return torch.bmm(a, b) if bias is None else torch.baddbmm(bias, a, b)
    if torch.is_grad_enabled() and any(t is not None and t.requires_grad for t in (a, b, bias)):
        return _PaddedBmm.apply(a, b, bias)
    return _bmm_padded(a, b, bias)


def bmm(a: torch.Tensor, b: torch.Tensor, bias: torch.Tensor | None = None, precision: str = "fp32") -> torch.Tensor:
    """Batched a (B, M, K) @ b (B, K, N) (+ bias (B, 1, N)): a member's result does not depend
    on the batch around it (CPU: see `_ALIGN_BYTES`), in `precision` (`PRECISIONS`)."""
    if precision == "fp32" or a.dtype != torch.float32:
        return _bmm_fp(a, b, bias)
    if has_bf16_units(a.device):  # bf16 operands on the matrix units, fp32 accumulation, bf16 result
        y = _bmm_fp(a.to(torch.bfloat16), b.to(torch.bfloat16), None).to(torch.float32)
    else:  # the same numbers without them
        y = round_bf16(_bmm_fp(round_bf16(a), round_bf16(b), None))
    return y if bias is None else y + bias


def expand_k(x: torch.Tensor, K: int) -> torch.Tensor:
    """(G, N, f) -> (G, K, N, f) (a view)."""
    return x.unsqueeze(1).expand(x.shape[0], K, *x.shape[1:])


def linear(p: dict, name: str, x: torch.Tensor, precision: str = "fp32") -> torch.Tensor:
    """x (G, K, N, in) -> (G, K, N, out) with weight (G, K, in, out), bias (G, K, 1, out)."""
    w, b = p[f"{name}.w"], p[f"{name}.b"]
    G, K, fin, fout = w.shape
    y = bmm(x.reshape(G * K, -1, fin), w.reshape(G * K, fin, fout), b.reshape(G * K, 1, fout), precision)
    return y.view(G, K, -1, fout)


def linear_shared(p: dict, name: str, x: torch.Tensor, precision: str = "fp32") -> torch.Tensor:
    """The same input for all K copies: x (G, N, in) -> (G, K, N, out) with one (N, in) x
    (in, K * out) product per member (no K-fold copy of the input)."""
    w, b = p[f"{name}.w"], p[f"{name}.b"]
    G, K, fin, fout = w.shape
    if K == 1:
        return linear(p, name, x.unsqueeze(1), precision)
    wk = w.permute(0, 2, 1, 3).reshape(G, fin, K * fout)  # (G, in, K*out)
    bk = b.permute(0, 2, 1, 3).reshape(G, 1, K * fout)  # (G, 1, K*out)
    y = bmm(x, wk, bk, precision)  # (G, N, K*out)
    return y.view(G, -1, K, fout).transpose(1, 2)  # (G, K, N, out)


def layernorm(p: dict, name: str, x: torch.Tensor, eps: float = 1e-5) -> torch.Tensor:
    """LayerNorm over the last dim with per-network affine (G, K, 1, h), in one addcmul."""
    y = nnf.layer_norm(x, x.shape[-1:], eps=eps)
    return torch.addcmul(p[f"{name}.b"], y, p[f"{name}.g"])


class _AffineTanh(torch.autograd.Function):
    """tanh(y * g + b) as 2 sigmoid(2 (y * g + b)) - 1 in place after one addcmul: the same
    bits as `tanh(torch.addcmul(b, y, g))` with one temporary instead of three. y (..., h)
    normalised activations, g and b broadcastable to y."""

    @staticmethod
    def forward(ctx, y, g, b):
        out = torch.addcmul(b, y, g).mul_(2.0).sigmoid_().mul_(2.0).sub_(1.0)
        ctx.save_for_backward(y, g, out)
        ctx.shapes = (g.shape, b.shape)
        return out

    @staticmethod
    def backward(ctx, grad):
        y, g, out = ctx.saved_tensors
        gv = torch.ops.aten.tanh_backward(grad, out)  # d/d(y g + b)
        gy = gv * g if ctx.needs_input_grad[0] else None
        gg = (gv * y).sum_to_size(ctx.shapes[0]) if ctx.needs_input_grad[1] else None
        gb = gv.sum_to_size(ctx.shapes[1]) if ctx.needs_input_grad[2] else None
        return gy, gg, gb


def layernorm_tanh(p: dict, name: str, x: torch.Tensor, eps: float = 1e-5) -> torch.Tensor:
    """tanh(layernorm(x)) (every LayerNorm of the networks is followed by tanh)."""
    if x.dtype != torch.float32 or x.device.type != "cpu":
        return tanh(layernorm(p, name, x, eps))
    return _AffineTanh.apply(nnf.layer_norm(x, x.shape[-1:], eps=eps), p[f"{name}.g"], p[f"{name}.b"])


def conv(
    x: torch.Tensor, w: torch.Tensor, b: torch.Tensor | None, stride: int = 1, groups: int = 1, precision: str = "fp32"
) -> torch.Tensor:
    """nnf.conv2d in `precision` (as `bmm`: bf16 operands and result, fp32 accumulation; the
    bias added in fp32). The kernel in channels-last layout like the images (the encoder's
    input is a channels-last view of (N, H, W, 3) frames): measured 4-5 % faster for the
    encoder's forward and backward at batch 128 and 256 on 2 CPU threads."""
    if x.dim() == 4 and x.is_contiguous(memory_format=torch.channels_last):
        w = w.contiguous(memory_format=torch.channels_last)
    if precision == "fp32" or x.dtype != torch.float32:
        return nnf.conv2d(x, w, b, stride=stride, groups=groups)
    if has_bf16_units(x.device):
        y = nnf.conv2d(x.to(torch.bfloat16), w.to(torch.bfloat16), None, stride=stride, groups=groups).to(torch.float32)
    else:
        y = round_bf16(nnf.conv2d(round_bf16(x), round_bf16(w), None, stride=stride, groups=groups))
    return y if b is None else y + b.view(1, -1, 1, 1)


def conv2d(p: dict, name: str, x: torch.Tensor, stride: int = 1, precision: str = "fp32") -> torch.Tensor:
    """Grouped convolution of G * K networks: x (N, G*K*c_in, H, W) -> (N, G*K*c_out, H', W');
    weight (G, K, c_out, c_in, k, k)."""
    w, b = p[f"{name}.w"], p[f"{name}.b"]
    G, K, co, ci, kh, kw = w.shape
    return conv(
        x, w.reshape(G * K * co, ci, kh, kw), b.reshape(G * K * co), stride=stride, groups=G * K, precision=precision
    )


def project(x: torch.Tensor) -> torch.Tensor:
    """proj(x) = sqrt(d) x / ||x|| over the last dim (the sqrt(d) sphere)."""
    d = x.shape[-1]
    return x * (d**0.5) / x.norm(dim=-1, keepdim=True).clamp_min(1e-12)
