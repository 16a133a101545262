"""The trainer behind the run store, named by import paths so that it crosses process
boundaries (spawn workers, submitit jobs) as plain strings.

A backend is four functions: ``config_to_dict(cfg) -> dict`` and ``config_from_dict(d) ->
cfg`` (a JSON round trip), ``shape_key(cfg) -> tuple`` (equal keys: trainable together as one
population) and ``train_runs(configs, run_dirs, *, device, progress, log) -> list[dict]``.
The default is the real trainer (``fb_core.train``); ``fb_core.experiments.synthetic`` is a
small deterministic stand-in with the same contract, used by the store's tests. A run store
carries its backend (``RunStore(root, backend=...)``), so that the functions over a store take
no backend of their own."""

from __future__ import annotations

import copy
import hashlib
import importlib
import json
from dataclasses import dataclass
from typing import Any, Callable, Mapping


def load(path: str) -> Callable:
    """'package.module:attribute' -> the attribute (imported on first use)."""
    module, _, attr = path.partition(":")
    return getattr(importlib.import_module(module), attr)


@dataclass(frozen=True)
class Backend:
    """Import paths of the four functions of a trainer."""

    train_runs: str = "fb_core.train.api:train_runs"  # trains a population, writes each run_dir
    config_to_dict: str = "fb_core.train.config:config_to_dict"  # cfg -> JSON-able nested dict
    config_from_dict: str = "fb_core.train.config:config_from_dict"  # inverse of config_to_dict
    shape_key: str = "fb_core.train.config:shape_key"  # equal keys -> one population
    make_config: str = "fb_core.train.config:make_config"  # (profile, **overrides) -> cfg

    def to_dict(self, cfg) -> dict:
        return load(self.config_to_dict)(cfg)

    def from_dict(self, d: Mapping) -> Any:
        return load(self.config_from_dict)(copy.deepcopy(dict(d)))

    def resolve(self, d: Mapping) -> dict:
        """A (possibly partial) config dict -> the canonical, fully resolved dict (defaults
        filled in by the trainer's own config class)."""
        return self.to_dict(self.from_dict(d))

    def make(self, train_profile: str, overrides: Mapping) -> dict:
        """The resolved dict of the trainer's config for a profile and overrides."""
        return self.to_dict(load(self.make_config)(train_profile, **dict(overrides)))

    def key(self, d: Mapping) -> tuple:
        return tuple(_freeze(load(self.shape_key)(self.from_dict(d))))

    def train(self) -> Callable:
        return load(self.train_runs)


DEFAULT_BACKEND = Backend()
SYNTHETIC_BACKEND = Backend(
    train_runs="fb_core.experiments.synthetic:train_runs",
    config_to_dict="fb_core.experiments.synthetic:config_to_dict",
    config_from_dict="fb_core.experiments.synthetic:config_from_dict",
    shape_key="fb_core.experiments.synthetic:shape_key",
    make_config="fb_core.experiments.synthetic:make_config",
)


def _freeze(x):
    if isinstance(x, (list, tuple)):
        return tuple(_freeze(v) for v in x)
    if isinstance(x, dict):
        return tuple(sorted((k, _freeze(v)) for k, v in x.items()))
    return x


def canonical_json(d: Mapping) -> str:
    """Sorted keys, no whitespace, no NaN: the same configuration always gives the same text."""
    return json.dumps(d, sort_keys=True, separators=(",", ":"), allow_nan=False)


def run_id(resolved: Mapping) -> str:
    """The run's id: the first 16 hex digits of sha256 of the canonical JSON of its fully
    resolved configuration. Two runs with the same configuration are the same run."""
    return hashlib.sha256(canonical_json(resolved).encode("utf-8")).hexdigest()[:16]


def deep_merge(base: Mapping, override: Mapping) -> dict:
    """A copy of base with override's leaves written over it (nested dicts merged)."""
    out = copy.deepcopy(dict(base))
    for key, value in override.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), Mapping):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out
