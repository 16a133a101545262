"""A selection of a profile's runs beyond figures and slices: ``--where FIELD=V1,V2`` keeps the
runs whose configuration takes one of the listed values of each named field, ``--set
FIELD=VALUE`` changes a field of every kept run (``sweep`` and ``status`` take both).

``--where`` only picks runs: their configurations, hence their ids, are the profile's own.
``--set`` changes the configuration, so the runs it makes are other runs with their own ids
(the profile's runs are never touched): e.g. a smoke test of a cluster before the real sweep,
``sweep --profile reduced --where seed=0 --where k=1,10 --set steps=300``, or the Slurm test
(tests/test_slurm.py), which trains a few hundred updates of a few of the reduced runs.
Runs that the override makes equal are one run (one id), used by every figure of each."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping, Sequence

from fb_core.errors import UsageError


@dataclass(frozen=True)
class Selection:
    where: tuple = ()  # ((field, (value, ...)), ...): a run is kept when every field takes a listed value
    overrides: tuple = ()  # ((field, value), ...): written over every kept run's configuration

    @classmethod
    def of(cls, where: Mapping | None = None, overrides: Mapping | None = None) -> "Selection":
        return cls(tuple((k, tuple(v)) for k, v in (where or {}).items()), tuple((overrides or {}).items()))

    def __bool__(self) -> bool:
        return bool(self.where or self.overrides)

    def describe(self) -> str:
        parts = [f"--where {k}={','.join(map(str, v))}" for k, v in self.where]
        parts += [f"--set {k}={v}" for k, v in self.overrides]
        return " ".join(parts)

    def apply(self, requests: Sequence, backend, what: str = "the selection") -> list:
        """The requests kept by `where`, each with `overrides` applied (resolved by the backend,
        new run ids, duplicates merged). UsageError where `where` keeps nothing."""
        from fb_core.experiments.backend import run_id
        from fb_core.experiments.figures import RunRequest
        from fb_core.experiments.slices import _matches

        kept = [r for r in requests if _matches(dict(r.config), dict(self.where))]
        if self.where and not kept:
            values = {k: sorted({r.config.get(k) for r in requests}, key=str) for k, _ in self.where}
            raise UsageError(
                f"invalid --where {self.describe_where()}: no run of {what} matches; its values are "
                + "; ".join(f"{k} {', '.join(map(str, v))}" for k, v in values.items())
            )
        if not self.overrides:
            return kept
        merged: dict[str, RunRequest] = {}
        for r in kept:
            cfg = backend.resolve({**dict(r.config), **dict(self.overrides)})
            rid = run_id(cfg)
            old = merged.get(rid)
            if old is None:
                merged[rid] = RunRequest(rid, cfg, r.studies, r.figures, r.claims, r.artifacts)
            else:

                def union(a, b):
                    return tuple(dict.fromkeys((*a, *b)))

                merged[rid] = RunRequest(
                    rid,
                    cfg,
                    union(old.studies, r.studies),
                    union(old.figures, r.figures),
                    tuple(sorted(set(old.claims) | set(r.claims))),
                    tuple(sorted(set(old.artifacts) | set(r.artifacts))),
                )
        return list(merged.values())

    def describe_where(self) -> str:
        return " ".join(f"{k}={','.join(map(str, v))}" for k, v in self.where)


def parse(where_items: Sequence[str] | None, set_items: Sequence[str] | None, fields: Mapping) -> Selection:
    """`--where FIELD=V1,V2` and `--set FIELD=VALUE` items -> a Selection. `fields` maps each
    configuration field to its default (the value's type); a bad field or value is a
    UsageError naming it and the valid choices."""
    names = ", ".join(sorted(fields))

    def value(opt: str, key: str, text: str):
        default = fields[key]
        try:
            if isinstance(default, bool):
                low = text.strip().lower()
                if low not in ("true", "false", "1", "0"):
                    raise ValueError
                return low in ("true", "1")
            if isinstance(default, int):
                f = float(text)
                if not f.is_integer():
                    raise ValueError
                return int(f)
            return type(default)(text.strip())
        except (TypeError, ValueError):
            raise UsageError(f"invalid {opt} {key}={text!r}: expected a {type(default).__name__}") from None

    def split(opt: str, item: str):
        if "=" not in item:
            raise UsageError(f"invalid {opt} {item!r}: use FIELD=VALUE with FIELD one of {names}")
        key, text = item.split("=", 1)
        key = key.strip()
        if key not in fields:
            raise UsageError(f"invalid {opt} field {key!r}: choose from {names}")
        return key, text

    where: dict = {}
    for item in where_items or ():
        key, text = split("--where", item)
        where.setdefault(key, [])
        where[key] += [value("--where", key, t) for t in text.split(",") if t.strip()]
        if not where[key]:
            raise UsageError(f"invalid --where {item!r}: give at least one value (FIELD=V1,V2)")
    overrides: dict = {}
    for item in set_items or ():
        key, text = split("--set", item)
        overrides[key] = value("--set", key, text)
    return Selection.of(where, overrides)


def train_config_fields() -> dict:
    """The real trainer's configuration fields and their defaults (what --where/--set name)."""
    import dataclasses

    from fb_core.train.config import TrainConfig

    d = TrainConfig()
    return {f.name: getattr(d, f.name) for f in dataclasses.fields(TrainConfig)}
