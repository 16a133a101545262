"""Hardware-free proxies of GPU cost, counted on any device (CPU included) with a
`TorchDispatchMode` that sees every aten operation the Python program issues:

- ops: non-view aten operations (on CUDA each is at least one kernel launch; views,
  reshapes and other metadata-only operations launch nothing and are not counted);
- bytes_allocated: bytes of the new tensors the counted operations return (in-place and
  `out=` results excluded);
- bytes_moved: bytes read (distinct tensor inputs) plus bytes written (tensor outputs) by
  the counted operations: the memory traffic when nothing stays in cache;
- syncs: operations that make the host wait for the device on CUDA: a tensor value read by
  the host (`aten._local_scalar_dense`: `item()`, `bool(t)`, `float(t)`, `if t:`) and
  data-dependent shapes (`nonzero`, `masked_select`, `unique`, ...), plus every host
  transfer the code reports through `host_read` (`.cpu()`, `.tolist()`, `.numpy()` of a
  device tensor: on a CPU tensor these do not dispatch, so the trainer's new path routes its
  few host reads through `host_read`, which counts them).

The counts are deterministic (the same program issues the same operations), so tests may
assert them; timings are not.
"""

from __future__ import annotations

import contextlib

import torch
from torch.utils._python_dispatch import TorchDispatchMode
from torch.utils._pytree import tree_flatten

_SYNC_OPS = {"_local_scalar_dense", "nonzero", "masked_select", "unique", "_unique", "_unique2", "unique_consecutive",
             "unique_dim", "repeat_interleave", "nonzero_static_dummy", "equal", "is_nonzero", "allclose"}
_FREE = {"detach", "alias", "lift_fresh", "_unsafe_view", "_to_copy_noop", "empty", "empty_like", "empty_strided", "set_", "resize_"}

_active: list["CostCounter"] = []


def host_read(x):
    """Mark a host read of a (possibly device) tensor: counted as one sync by the active
    counters; returns x unchanged (the caller then calls .cpu()/.tolist())."""
    for c in _active:
        if c.paused:
            continue
        c.syncs += 1
        c.sync_names["host_read"] = c.sync_names.get("host_read", 0) + 1
    return x


@contextlib.contextmanager
def host_side():
    """A block that works on host (CPU) tensors by design, e.g. sim='host''s CPU
    environments: its operations would not touch the device on CUDA, so the active counters
    ignore it."""
    paused = list(_active)
    for c in paused:
        c.paused += 1
    try:
        yield
    finally:
        for c in paused:
            c.paused -= 1


def _nbytes(t) -> int:
    return t.numel() * t.element_size() if isinstance(t, torch.Tensor) else 0


class CostCounter(TorchDispatchMode):
    """Counts ops, bytes and syncs of everything run inside `with CostCounter() as c:`."""

    def __init__(self):
        super().__init__()
        self.ops = 0
        self.view_ops = 0
        self.bytes_allocated = 0
        self.bytes_read = 0
        self.bytes_written = 0
        self.syncs = 0
        self.sync_names: dict[str, int] = {}
        self.by_op: dict[str, int] = {}
        self.paused = 0
        self.bytes_by_op: dict[str, int] = {}

    @property
    def bytes_moved(self) -> int:
        return self.bytes_read + self.bytes_written

    def __enter__(self):
        _active.append(self)
        return super().__enter__()

    def __exit__(self, *exc):
        _active.remove(self)
        return super().__exit__(*exc)

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        kwargs = kwargs or {}
        out = func(*args, **kwargs)
        if self.paused:
            return out
        name = func.overloadpacket.__name__
        if name in _SYNC_OPS:
            self.syncs += 1
            self.sync_names[name] = self.sync_names.get(name, 0) + 1
        if func.is_view or name in _FREE or torch.Tag.view_copy in func.tags:
            self.view_ops += 1
            return out
        self.ops += 1
        self.by_op[name] = self.by_op.get(name, 0) + 1
        ins, _ = tree_flatten((args, kwargs))
        outs, _ = tree_flatten(out)
        inplace = name.endswith("_") or "out" in kwargs
        seen, r = set(), 0
        for t in ins:  # a tensor read twice by one kernel (g * g) is read once from memory
            if isinstance(t, torch.Tensor) and (t.data_ptr(), t.numel(), t.dtype) not in seen:
                seen.add((t.data_ptr(), t.numel(), t.dtype))
                r += _nbytes(t)
        self.bytes_read += r
        w = sum(_nbytes(t) for t in outs)
        self.bytes_by_op[name] = self.bytes_by_op.get(name, 0) + r + w
        self.bytes_written += w
        if not inplace:
            self.bytes_allocated += w
        return out

    def summary(self, per: int = 1) -> dict:
        """The counts divided by `per` (e.g. the number of updates counted)."""
        return {"ops": self.ops / per, "bytes_allocated": self.bytes_allocated / per,
                "bytes_moved": self.bytes_moved / per, "bytes_written": self.bytes_written / per,
                "syncs": self.syncs / per}


@contextlib.contextmanager
def cuda_sync_debug(device):
    """On CUDA, make any implicit host sync raise (torch.cuda.set_sync_debug_mode('error'))
    for the block; elsewhere a no-op."""
    if torch.device(device).type != "cuda":
        yield
        return
    old = torch.cuda.get_sync_debug_mode()
    torch.cuda.set_sync_debug_mode("error")
    try:
        yield
    finally:
        torch.cuda.set_sync_debug_mode(old)
