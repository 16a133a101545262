"""Validation of user-facing values. Each check raises `UsageError` naming the value and the
valid range or choices, and returns the parsed value."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Iterable, Sequence

from fb_core.errors import UsageError


def choice(name: str, value: str, choices: Iterable[str]) -> str:
    choices = list(choices)
    if value not in choices:
        raise UsageError(f"invalid {name} {value!r}: choose from {', '.join(map(repr, choices))}")
    return value


def positive_int(name: str, value, minimum: int = 1) -> int:
    """An integer >= minimum. Accepts ints and integer-valued strings (not '2.5')."""
    try:
        if isinstance(value, bool):
            raise ValueError
        if isinstance(value, float):
            if not value.is_integer():
                raise ValueError
            parsed = int(value)
        else:
            parsed = int(str(value).strip())
    except (TypeError, ValueError):
        raise UsageError(f"invalid {name} {value!r}: must be an integer >= {minimum}") from None
    if parsed < minimum:
        raise UsageError(f"invalid {name} {value!r}: must be an integer >= {minimum}")
    return parsed


def float_in(name: str, value, low: float, high: float, *, closed: bool = False) -> float:
    """A finite float in the open interval (low, high), or the closed one with closed=True."""
    interval = f"[{low}, {high}]" if closed else f"({low}, {high})"
    try:
        parsed = float(value)
    except (TypeError, ValueError):
        raise UsageError(f"invalid {name} {value!r}: must be a number in {interval}") from None
    inside = (low <= parsed <= high) if closed else (low < parsed < high)
    if not math.isfinite(parsed) or not inside:
        raise UsageError(f"invalid {name} {value!r}: must be a number in {interval}")
    return parsed


def discount(value, name: str = "gamma") -> float:
    return float_in(name, value, 0.0, 1.0)


def probability(value, name: str = "slip") -> float:
    return float_in(name, value, 0.0, 1.0, closed=True)


def int_list(name: str, text, minimum: int = 1) -> list[int]:
    """'1,10' -> [1, 10]; each element checked by positive_int."""
    items = [t for t in str(text).split(",") if t.strip()]
    if not items:
        raise UsageError(f"invalid {name} {text!r}: give one or more integers >= {minimum}, comma-separated")
    return [positive_int(name, t, minimum) for t in items]


def float_list(name: str, text, low: float, high: float) -> list[float]:
    items = [t for t in str(text).split(",") if t.strip()]
    if not items:
        raise UsageError(f"invalid {name} {text!r}: give one or more numbers in ({low}, {high}), comma-separated")
    return [float_in(name, t, low, high) for t in items]


def writable_file(name: str, path) -> Path:
    """A file path whose folder exists (or can be created) and is writable. Creates nothing."""
    path = Path(path)
    parent = path.parent if str(path.parent) else Path(".")
    probe = parent
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if path.is_dir():
        raise UsageError(f"invalid {name} {str(path)!r}: is a folder, give a file path")
    if not probe.is_dir() or not os.access(probe, os.W_OK):
        raise UsageError(f"invalid {name} {str(path)!r}: folder {str(probe)!r} is not writable")
    return path


def writable_dir(name: str, path) -> Path:
    """A folder that exists and is writable, or can be created. Creates nothing."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise UsageError(f"invalid {name} {str(path)!r}: exists and is not a folder")
    probe = path
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    if not probe.is_dir() or not os.access(probe, os.W_OK):
        raise UsageError(f"invalid {name} {str(path)!r}: {str(probe)!r} is not a writable folder")
    return path


def names(name: str, values: Sequence[str], choices: Iterable[str]) -> list[str]:
    choices = list(choices)
    return [choice(name, v, choices) for v in values]
