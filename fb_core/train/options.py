"""How the trainer executes (not what it computes): speed options of the population trainer.

Every option changes no number of a run unless its docstring says so; the ones that do
are part of the run's identity only through their effect on fp rounding on CUDA, which is
never bit-for-bit reproducible anyway.
"""

from __future__ import annotations

from dataclasses import dataclass, fields, replace


@dataclass(frozen=True)
class TrainerOptions:
    """Execution options of `FBAgent` / `PopulationTrainer` (all documented)."""

    tf32: bool = False
    """CUDA only: TF32 matmuls and convolutions (torch.backends 'high' precision). Changes the
    numbers at about 1e-3 relative; off by default; no effect on CPU. Effect measured by the
    device check (benchmarks/device_check.py), not on CPU."""
    grouped_conv: str = "auto"
    """Pixel encoder: 'loop' = one convolution chain per member (bit-for-bit member
    independence on CPU), 'grouped' = one grouped convolution for the population (fewer
    launches; the convolution algorithm depends on the number of groups, so a member's
    numbers differ at about 1e-6 between population sizes), 'auto' = grouped on CUDA, loop
    on CPU."""

    compile: str = "off"
    """torch.compile of the update (the FB losses and their backward, `FBAgent.fb_grads`; the
    actor's step, `FBAgent.actor_grad`; Adam) and of the masked environment step
    (`PointMaze.step_masked`: kmax x about 45 small kernels per agent step eagerly,
    launch-bound on a GPU): 'off', 'default', 'reduce-overhead' (CUDA graphs) or
    'max-autotune'. The gradient calls are the only graph breaks. Counted on CPU with inductor
    at the paper's sizes, G = 1 (`python cli.py train bench --compiled`, before the one-path
    update): 161 kernel launches and about 421 MB moved per update against eager's 436 and
    513 MB, at 12.9 agent-updates/s against 12.2, interleaved medians. Off by default: on CPU
    it compiles for a minute or more per population shape for a few percent, and its GPU
    speed is unmeasured. Changes the numbers at fp32 rounding (fusion reorders arithmetic;
    tested against eager)."""
    compile_backend: str = "inductor"
    """The torch.compile backend of `compile` ('eager' traces without generating code: tests)."""

    def use_grouped_conv(self, device) -> bool:
        import torch

        if self.grouped_conv not in ("auto", "loop", "grouped"):
            raise ValueError(f"invalid grouped_conv {self.grouped_conv!r}: choose from 'auto', 'loop', 'grouped'")
        if self.grouped_conv == "auto":
            return torch.device(device).type == "cuda"
        return self.grouped_conv == "grouped"

    def as_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def replace(self, **kw) -> "TrainerOptions":
        return replace(self, **kw)


DEFAULT = TrainerOptions()
