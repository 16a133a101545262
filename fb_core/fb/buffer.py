"""Replay buffer of a population: one ring buffer per member, stored as (G, capacity, f)
tensors. Every member adds the same number of transitions per step, so the write pointer and
the size are shared. Sampling takes uniforms (G, N) drawn from the members' own generators."""

from __future__ import annotations

import torch


class PopulationReplay:
    def __init__(self, G: int, capacity: int, fields: dict[str, int], device="cpu"):
        self.G, self.capacity = G, int(capacity)
        self.data = {n: torch.zeros(G, self.capacity, f, device=device) for n, f in fields.items()}  # (G, C, f)
        self.ptr = 0
        self.size = 0

    def add(self, **values: torch.Tensor) -> None:
        """values: name -> (G, n, f); n rows written at the pointer (wrapping)."""
        n = next(iter(values.values())).shape[1]
        dev = next(iter(self.data.values())).device
        idx = (torch.arange(n, device=dev) + self.ptr) % self.capacity  # on the device: no copy
        for name, v in values.items():
            self.data[name].index_copy_(1, idx, v.to(self.data[name].dtype))
        self.ptr = (self.ptr + n) % self.capacity
        self.size = min(self.size + n, self.capacity)

    def indices(self, u: torch.Tensor) -> torch.Tensor:
        """Uniforms (G, N) in [0, 1) -> indices (G, N) into the filled part."""
        return (u * self.size).long().clamp_max(max(self.size - 1, 0))

    def gather(self, name: str, idx: torch.Tensor) -> torch.Tensor:
        """(G, N) indices -> (G, N, f)."""
        t = self.data[name]
        return torch.gather(t, 1, idx.unsqueeze(-1).expand(*idx.shape, t.shape[-1]))

    def state(self, g: int) -> dict:
        """Member g's contents (only the filled part) for a checkpoint."""
        return {
            "ptr": self.ptr,
            "size": self.size,
            "data": {n: t[g, : self.size].clone().cpu() for n, t in self.data.items()},
        }

    def load_state(self, g: int, state: dict) -> None:
        self.ptr, self.size = int(state["ptr"]), int(state["size"])
        for n, t in self.data.items():
            t[g, : self.size] = state["data"][n].to(t.device)
