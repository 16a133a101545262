"""The trainer's two hooks for the cost counters of fb_core.measure.proxies: `host_read` marks a
host read of a tensor (one sync for each active counter), `host_side` a block that works on host
tensors by design (the counters ignore it). With no counter active both do nothing."""

from __future__ import annotations

import contextlib

_active: list = []  # the active fb_core.measure.proxies.CostCounter objects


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
