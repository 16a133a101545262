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


def _path(name: str, value) -> Path:
    """A path argument that is not empty and holds no NUL byte."""
    text = str(value) if value is not None else ""
    if not text.strip() or "\x00" in text:
        raise UsageError(f"invalid {name} {text!r}: give a file system path")
    return Path(text)


def _creatable_in(name: str, path: Path, shown: Path | None = None) -> Path:
    """The nearest existing folder at or above `path`'s missing part, checked by creating (and
    at once removing) a temporary file in it: os.access says yes for root even on read-only or
    virtual file systems such as /proc."""
    import tempfile

    probe = path
    while not probe.exists():
        if probe.parent == probe:
            break
        probe = probe.parent
    shown = path if shown is None else shown
    if not probe.is_dir():
        raise UsageError(f"invalid {name} {str(shown)!r}: {str(probe)!r} is not a folder")
    try:
        with tempfile.TemporaryFile(dir=probe):
            pass
    except OSError as exc:
        raise UsageError(
            f"invalid {name} {str(shown)!r}: cannot write in folder {str(probe)!r} ({exc.strerror or exc})"
        ) from None
    return probe


def writable_file(name: str, path) -> Path:
    """A file path that is not a folder, whose folder exists and accepts files. Creates nothing."""
    raw = str(path) if path is not None else ""
    path = _path(name, path)
    if path.is_dir() or raw.endswith(os.sep):
        raise UsageError(f"invalid {name} {str(path)!r}: is a folder, give a file path")
    if path.exists() and not path.is_file():
        raise UsageError(f"invalid {name} {str(path)!r}: exists and is not a regular file")
    parent = path.parent if str(path.parent) else Path(".")
    if not parent.exists():
        raise UsageError(f"invalid {name} {str(path)!r}: folder {str(parent)!r} does not exist")
    _creatable_in(name, parent, path)
    return path


def writable_dir(name: str, path) -> Path:
    """A folder that exists and accepts files, or can be created. Creates nothing."""
    path = _path(name, path)
    if path.exists() and not path.is_dir():
        raise UsageError(f"invalid {name} {str(path)!r}: exists and is not a folder")
    _creatable_in(name, path)
    return path


def readable_dir(name: str, path) -> Path:
    """A folder to read that may not exist yet (a run store nothing was written to reads as
    empty), but is not a file, and is a well-formed path."""
    path = _path(name, path)
    if path.exists() and not path.is_dir():
        raise UsageError(f"invalid {name} {str(path)!r}: exists and is not a folder")
    if path.is_dir() and not os.access(path, os.R_OK | os.X_OK):
        raise UsageError(f"invalid {name} {str(path)!r}: folder is not readable")
    return path


def readable_file(name: str, path) -> Path:
    """A regular file that exists and can be read (an input)."""
    path = _path(name, path)
    if not path.exists():
        raise UsageError(f"invalid {name} {str(path)!r}: no such file")
    if not path.is_file():
        raise UsageError(f"invalid {name} {str(path)!r}: not a regular file")
    if not os.access(path, os.R_OK):
        raise UsageError(f"invalid {name} {str(path)!r}: not readable")
    return path


def names(name: str, values: Sequence[str], choices: Iterable[str]) -> list[str]:
    choices = list(choices)
    return [choice(name, v, choices) for v in values]
