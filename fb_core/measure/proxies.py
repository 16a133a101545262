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
  data-dependent shapes (`nonzero`, `masked_select`, `unique`, ...). (`.cpu()` of a CPU
  tensor does not dispatch: a host copy shows as a sync on CUDA only, where
  `cuda_sync_debug` catches it.)

The counts are deterministic (the same program issues the same operations), so tests may
assert them; timings are not.
"""

from __future__ import annotations

import contextlib

import torch
from torch.utils._python_dispatch import TorchDispatchMode
from torch.utils._pytree import tree_flatten


_SYNC_OPS = {
    "_local_scalar_dense",
    "nonzero",
    "masked_select",
    "unique",
    "_unique",
    "_unique2",
    "unique_consecutive",
    "unique_dim",
    "repeat_interleave",
    "nonzero_static_dummy",
    "equal",
    "is_nonzero",
    "allclose",
}
_FREE = {
    "detach",
    "alias",
    "lift_fresh",
    "_unsafe_view",
    "_to_copy_noop",
    "empty",
    "empty_like",
    "empty_strided",
    "set_",
    "resize_",
}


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
        self.bytes_by_op: dict[str, int] = {}

    @property
    def bytes_moved(self) -> int:
        return self.bytes_read + self.bytes_written

    def __torch_dispatch__(self, func, types, args=(), kwargs=None):
        kwargs = kwargs or {}
        out = func(*args, **kwargs)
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
        return {
            "ops": self.ops / per,
            "bytes_allocated": self.bytes_allocated / per,
            "bytes_moved": self.bytes_moved / per,
            "bytes_written": self.bytes_written / per,
            "syncs": self.syncs / per,
        }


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


# ---------------------------------------------------------------------------------------------
# Kernel launches from the profiler: works for compiled code too (CostCounter cannot: an active
# TorchDispatchMode makes torch.compile fall back to eager).

#: aten operations that launch no kernel (metadata, allocation, host-side dtype logic)
_NO_KERNEL = {
    "view",
    "reshape",
    "as_strided",
    "slice",
    "detach",
    "expand",
    "transpose",
    "unsqueeze",
    "squeeze",
    "permute",
    "select",
    "t",
    "alias",
    "_unsafe_view",
    "empty",
    "empty_strided",
    "empty_like",
    "resolve_conj",
    "resolve_neg",
    "lift_fresh",
    "result_type",
    "split",
    "unbind",
    "narrow",
    "view_as",
    "expand_as",
    "_reshape_alias",
    "chunk",
    "contiguous",
    "to",
    "type_as",
    "flatten",
    "unflatten",
    "movedim",
    "diagonal",
    "split_with_sizes",
    "_local_scalar_dense",
    "item",
    "is_nonzero",
    "set_",
    "resize_",
    "lift_fresh_copy",
    "_to_copy_noop",
    "size",
    "stride",
    "numel",
    "dim",
}


def _kernel_event(name: str) -> bool:
    """An inductor-generated kernel (recorded with torch._inductor.config.cpp.enable_kernel_profile)."""
    return "cpp_fused" in name or name.startswith("triton_")


def _elements(shapes) -> list[int]:
    """Element counts of the tensors in a profiler event's input_shapes (nested for lists)."""
    out = []
    for sh in shapes:
        if isinstance(sh, (list, tuple)) and sh and all(isinstance(x, int) for x in sh):
            n = 1
            for x in sh:
                n *= x
            out.append(n)
        elif isinstance(sh, (list, tuple)) and sh:
            out += _elements(sh)
    return out


def profiled_launches(fn) -> dict:
    """Kernel launches of one call of fn(), from torch.profiler's CPU events: every
    inductor-generated kernel (compile with torch._inductor.config.cpp.enable_kernel_profile
    on, so that each records an event) plus every aten operation that is neither a view nor an
    allocation and is not called from inside another counted operation (a composite op is one
    launch, its internals are not; `contiguous` and `to` are free unless they copy, and then
    their copy_ counts). On the eager path this is CostCounter's `ops` up to the ops the
    dispatch mode sees below a composite; `tests/test_train_lean.py` compares the two.
    `bytes_outside_graphs` estimates the memory traffic of the counted aten operations that
    run outside compiled graphs, from their recorded input shapes at 4 bytes an element (reads:
    every input; writes: the first input for an in-place op, else the largest input); the
    traffic inside compiled graphs is inductor's count (`bench_compiled`).
    Returns {"launches", "generated_kernels", "aten_ops", "by_name", "bytes_outside_graphs"}."""
    from collections import Counter

    from torch.profiler import ProfilerActivity, profile

    with profile(activities=[ProfilerActivity.CPU], record_shapes=True) as prof:
        fn()
    by = Counter()
    kernels, outside = 0, 0
    for e in prof.events():
        name = e.name
        if _kernel_event(name):
            kernels += 1
            continue
        if not name.startswith("aten::") or name[6:] in _NO_KERNEL:
            continue
        parent, nested, in_graph = e.cpu_parent, False, False
        while parent is not None:
            pn = parent.name
            if (pn.startswith("aten::") and pn[6:] not in _NO_KERNEL) or _kernel_event(pn):
                nested = True
                break
            in_graph = in_graph or "CompiledFxGraph" in pn
            parent = parent.cpu_parent
        if nested:
            continue
        by[name[6:]] += 1
        if not in_graph:
            sizes = _elements(e.input_shapes or [])
            if sizes:
                outside += 4 * (sum(sizes) + (sizes[0] if name.endswith("_") else max(sizes)))
    aten = sum(by.values())
    return {
        "launches": kernels + aten,
        "generated_kernels": kernels,
        "aten_ops": aten,
        "by_name": dict(by),
        "bytes_outside_graphs": outside,
    }
