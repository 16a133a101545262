"""The CPU a process runs on, as the figures' provenance and the results bundles record it:
the model name and the instruction-set flags that decide which kernels PyTorch's CPU code
runs (AVX2, AVX-512, AMX), read from the kernel's cpuinfo on Linux. Nothing here is a path
a page prints."""

from __future__ import annotations

import os
import platform
from pathlib import Path

CPUINFO = Path("/proc/cpuinfo")
#: The flags recorded, in the order they are named: AVX2, the AVX-512 foundation and its bf16
#: extension, and AMX's tile, bf16 and int8 units (what oneDNN and ATen pick their kernels by).
ISA_FLAGS = ("avx2", "avx512f", "avx512_bf16", "amx_tile", "amx_bf16", "amx_int8")


def isa_text(flags, read: bool = True) -> str:
    """'AVX2, AVX-512 (avx512f, avx512_bf16), no AMX': each family present or not, from the
    recorded `flags`; 'instruction-set flags not read' when they could not be (`read` False)."""
    if not read:
        return "instruction-set flags not read"
    flags = set(flags)
    order = {f: i for i, f in enumerate(ISA_FLAGS)}
    avx512 = sorted((f for f in flags if f.startswith("avx512")), key=lambda f: (order.get(f, len(order)), f))
    amx = sorted((f for f in flags if f.startswith("amx")), key=lambda f: (order.get(f, len(order)), f))
    return ", ".join(
        [
            "AVX2" if "avx2" in flags else "no AVX2",
            f"AVX-512 ({', '.join(avx512)})" if avx512 else "no AVX-512",
            f"AMX ({', '.join(amx)})" if amx else "no AMX",
        ]
    )


def cpu_info(cpuinfo: Path | str = CPUINFO) -> dict:
    """{model, flags (the ISA_FLAGS present), flags_read, isa (isa_text), cores, machine}: the
    CPU of this process. Outside Linux (no cpuinfo) the model is platform.processor()'s and
    the flags are not read."""
    model, flags, read = "", [], False
    try:
        text = Path(cpuinfo).read_text(errors="replace")
    except OSError:
        text = ""
    for line in text.splitlines():
        key, _, value = line.partition(":")
        key = key.strip()
        if key in ("model name", "Model", "cpu model") and not model:
            model = value.strip()
        elif key in ("flags", "Features") and not read:
            present = set(value.split())
            flags, read = [f for f in ISA_FLAGS if f in present], True
    model = model or platform.processor() or "unrecorded"
    return {
        "model": model,
        "flags": flags,
        "flags_read": read,
        "isa": isa_text(flags, read),
        "cores": os.cpu_count(),
        "machine": platform.machine(),
    }


def cpu_text(info: dict) -> str:
    """'AMD EPYC (2 cores; AVX2, AVX-512 (avx512f, avx512_bf16), no AMX)'."""
    cores = f"{info['cores']} cores; " if info.get("cores") else ""
    return f"{info.get('model') or 'unrecorded'} ({cores}{info.get('isa') or isa_text(info.get('flags', []))})"
