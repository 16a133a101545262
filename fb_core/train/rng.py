"""Counter-based random streams of a population, on the trainer's device (sim='device').

Every number is a pure function of (member seed, stream, counter, index): a 32-bit integer
hash (xorshift-multiply rounds, constants below 2^31 so every product fits in int64 on CPU
and CUDA alike) of the member's key and the position of the number. Hence

- a member's numbers depend on its seed only, never on the population around it;
- nothing to save for a resume: the counter is the training step;
- one batched draw for all members (no per-member generator, no host-to-device copy), the
  same integers on CPU and CUDA.

Uniforms have 24 bits (float32 in [0, 1)); replay indices are exact integer
multiply-shifts of 32-bit draws (bias below size / 2^32); normals are Box-Muller of two
uniforms. The transcendental functions of Box-Muller run on rows padded to a multiple of 64
numbers, so that on CPU a member's numbers go through the same vectorised code path alone
and in a population (bit-for-bit member independence, one thread).
"""

from __future__ import annotations

import math

import torch

_M32 = 0xFFFFFFFF
_C1, _C2, _C3 = 0x7FEB352D, 0x2C1B3C6D, 0x297A2D39


def _mix(x: torch.Tensor) -> torch.Tensor:
    """A 32-bit integer hash of int64 tensors holding values in [0, 2^32)."""
    x = x ^ (x >> 16)
    x = (x * _C1) & _M32
    x = x ^ (x >> 15)
    x = (x * _C2) & _M32
    x = x ^ (x >> 16)
    x = (x * _C3) & _M32
    return x ^ (x >> 15)


def _pad(n: int) -> int:
    return -(-n // 64) * 64


class CounterRNG:
    """Random streams of G members: `seeds` (G,) 63-bit integers."""

    def __init__(self, seeds: list[int], device="cpu"):
        self.device = torch.device(device)
        s = torch.tensor([[int(x) & _M32, (int(x) >> 32) & _M32] for x in seeds], dtype=torch.long)
        self.keys = s.to(self.device)  # (G, 2)

    def bits(self, stream: int, counter: int, n: int, rows=None) -> torch.Tensor:
        """(G, n) int64 in [0, 2^32): draw `counter` of stream `stream` (Python ints)."""
        c = (int(counter) * 1024 + int(stream)) & ((1 << 62) - 1)
        k = self.keys if rows is None else self.keys[rows]
        key = _mix(
            k[:, 0] ^ _mix(torch.full_like(k[:, 0], c & _M32) ^ _mix(torch.full_like(k[:, 0], (c >> 32) & _M32)))
        )
        key2 = _mix(k[:, 1] ^ key)  # (G,)
        idx = torch.arange(n, device=self.device, dtype=torch.long)
        return _mix(_mix(idx[None, :] ^ key[:, None]) ^ key2[:, None])  # (G, n)

    def bits_many(self, requests: list[tuple[int, int, int]]) -> list[torch.Tensor]:
        """`bits` of several (stream, counter, n) requests of one counter in one pass of integer
        operations (elementwise and exact: the same numbers as one `bits` call per request, in
        a few dozen operations instead of about 80 per request). The streams' offsets and the
        index vectors are made once per request layout and kept on the device, so a call makes
        no host-to-device copy and no host sync."""
        counter = int(requests[0][1])
        if any(int(c) != counter for _, c, _ in requests) or any(not 0 <= int(st) < 1024 for st, _, _ in requests):
            raise ValueError("bits_many: one counter, streams in [0, 1024)")
        layout = tuple((int(st), int(n)) for st, _, n in requests)
        cache = self.__dict__.setdefault("_layouts", {})
        if layout not in cache:
            sizes = [n for _, n in layout]
            streams = torch.tensor([st for st, _ in layout], dtype=torch.long)
            seg = torch.repeat_interleave(torch.arange(len(sizes)), torch.tensor(sizes))
            idx = torch.cat([torch.arange(n, dtype=torch.long) for n in sizes])
            cache[layout] = (sizes, streams.to(self.device), seg.to(self.device), idx.to(self.device))
        sizes, streams, seg, idx = cache[layout]
        # c = (counter * 1024 + stream) mod 2^62: the stream only fills the 10 low bits (no carry)
        base = (counter * 1024) & ((1 << 62) - 1)
        k = self.keys
        lo = streams + (base & _M32)  # (S,)
        hi = _mix(torch.full_like(k[:, :1], (base >> 32) & _M32))  # (G, 1), the same for every stream
        key = _mix(k[:, :1] ^ _mix(lo[None, :] ^ hi))  # (G, S)
        key2 = _mix(k[:, 1:] ^ key)  # (G, S)
        out = _mix(_mix(idx[None, :] ^ key[:, seg]) ^ key2[:, seg])  # (G, T)
        return list(out.split(sizes, dim=1))

    def draws(self, requests: list[tuple]) -> list[torch.Tensor]:
        """Several draws at once, as `uniform`, `index` and `normal` would give them one by one:
        requests ('uniform', stream, counter, n), ('index', stream, counter, n, size) or
        ('normal', stream, counter, n)."""
        spec = [(r[1], r[2], 2 * _pad(-(-int(r[3]) // 2)) if r[0] == "normal" else int(r[3])) for r in requests]
        out = []
        for r, b in zip(requests, self.bits_many(spec)):
            if r[0] == "uniform":
                out.append((b >> 8).to(torch.float32) * (2.0**-24))
            elif r[0] == "index":
                out.append((b * int(r[4])) >> 32)
            elif r[0] == "normal":
                out.append(self._box_muller(b, int(r[3])))
            else:
                raise ValueError(f"invalid draw {r[0]!r}: choose from 'uniform', 'index', 'normal'")
        return out

    def uniform(self, stream: int, counter: int, n: int) -> torch.Tensor:
        """(G, n) float32 uniforms in [0, 1), 24 bits."""
        return (self.bits(stream, counter, n) >> 8).to(torch.float32) * (2.0**-24)

    def index(self, stream: int, counter: int, n: int, size: int) -> torch.Tensor:
        """(G, n) int64 uniform in [0, size) (size < 2^31), multiply-shift of 32 bits."""
        return (self.bits(stream, counter, n) * int(size)) >> 32

    def normal(self, stream: int, counter: int, n: int) -> torch.Tensor:
        """(G, n) float32 standard normals (Box-Muller)."""
        half = _pad(-(-n // 2))
        return self._box_muller(self.bits(stream, counter, 2 * half), n)

    @staticmethod
    def _box_muller(b: torch.Tensor, n: int) -> torch.Tensor:
        """(G, 2 * half) bits -> (G, n) normals."""
        half = b.shape[1] // 2
        u1 = ((b[:, :half] >> 8).to(torch.float32) + 1.0) * (2.0**-24)  # (0, 1]
        u2 = (b[:, half:] >> 8).to(torch.float32) * (2.0**-24)
        r = torch.sqrt(-2.0 * torch.log(u1))
        t = (2.0 * math.pi) * u2
        return torch.cat([r * torch.cos(t), r * torch.sin(t)], dim=1)[:, :n]
