"""tab:hyperparameters, generated from the code: the full profile's resolved configuration
(the paper's table), beside the reduced profile's, with the reason for every deviation
(``fb_core.experiments.profiles.REDUCED.reasons``). Values are read from the trainer's
resolved configs and the profiles' run lists, so the table cannot drift from what runs.
A test checks that every deviation has a reason and every reason a deviation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from scipy import stats

from fb_core.experiments.backend import DEFAULT_BACKEND, Backend
from fb_core.experiments.figures import profile_runs
from fb_core.experiments.profiles import FULL, REDUCED, Profile

#: The rows of the paper's table, in its order: (label, field or derived key).
PAPER_ROWS = (
    ("Training steps (gradient update)", "steps"),
    ("Reward type", "reward"),
    ("Hidden layers (Forward, Backward, Actor)", "hidden"),
    ("Ensemble (Forward)", "ensemble"),
    ("Learning rate (Backward)", "lr_b"),
    ("Learning rate (Actor)", "lr_actor"),
    ("Learning rate (Forward)", "lr_f"),
    ("Batch size (state)", "batch_size"),
    ("Batch size (image)", "batch_size_image"),
    ("Replay buffer size", "replay_size"),
    ("FB orthogonal loss coef.", "orth_coef"),
    ("z-latent: buffer data vs. random sampling ratio", "z_buffer_ratio"),
    ("z-latent: hold steps before resampling", "z_hold"),
)

#: Rows describing the sweep (derived from the profile's runs).
SWEEP_ROWS = (
    ("Seeds", "seeds"), ("k values (Four-Rooms)", "k values"), ("d values (Four-Rooms)", "d values"),
    ("Nominal gamma values (Four-Rooms)", "gamma values"), ("Environments", "environments"),
    ("Image runs", "image runs"), ("Runs", "runs"), ("Agent-updates in all", "agent updates"),
)


def _fmt(v) -> str:
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, (list, tuple)):
        return ", ".join(_fmt(x) for x in v)
    return str(v)


def _values(profile: Profile, backend: Backend) -> dict:
    base = backend.make(profile.train_profile, dict(profile.overrides))
    image = backend.make(profile.train_profile, {**profile.overrides, "obs": "pixels"})
    vals = dict(base)
    vals["reward"] = "sparse (0/1, goal reached)"
    vals["hidden"] = f"[{base['hidden']}, {base['hidden']}]"
    vals["batch_size_image"] = image["batch_size"]
    runs = [r.config for r in profile_runs(profile, backend=backend)]
    fr = [c for c in runs if c["env"] == "four-rooms" and c["obs"] == "state"]
    vals["seeds"] = f"{len({c['seed'] for c in runs})} ({_fmt(sorted({c['seed'] for c in runs}))})"
    vals["k values"] = _fmt(sorted({c["k"] for c in fr}))
    vals["d values"] = _fmt(sorted({c["d"] for c in fr}))
    vals["gamma values"] = _fmt(sorted({c["gamma"] for c in fr}))
    vals["environments"] = _fmt(sorted({c["env"] for c in runs}))
    vals["image runs"] = str(sum(c["obs"] == "pixels" for c in runs))
    vals["runs"] = str(len(runs))
    vals["agent updates"] = f"{sum(c['steps'] for c in runs):.3g}"
    return vals


def hyperparameter_table(full: Profile = FULL, reduced: Profile = REDUCED,
                         backend: Backend = DEFAULT_BACKEND) -> list[dict]:
    """Rows {section, parameter, field, full, reduced, reason}: the paper's rows, then every
    other field of the trainer's config, then the sweep. `reason` is '' where equal."""
    fv, rv = _values(full, backend), _values(reduced, backend)
    listed = {f for _, f in PAPER_ROWS}
    per_run = ("env", "obs", "k", "gamma", "seed")  # vary within a profile: see the sweep rows
    other = [(name, name) for name in fv if name not in listed and name in rv
             and name not in per_run and name not in dict(SWEEP_ROWS).values()]
    rows = []
    for section, entries in (("paper table", PAPER_ROWS), ("other settings", other), ("sweep", SWEEP_ROWS)):
        for label, key in entries:
            f, r = _fmt(fv[key]), _fmt(rv[key])
            reason = ""
            if f != r:
                reason = reduced.reasons.get(key) or reduced.reasons.get(key.removesuffix("_image")) \
                    or "(no reason recorded)"
            rows.append({"section": section, "parameter": label, "field": key, "full": f,
                         "reduced": r, "reason": reason})
    return rows


def hyperparameter_markdown(rows=None) -> str:
    rows = rows if rows is not None else hyperparameter_table()
    lines = ["| parameter | full (paper) | reduced | why the reduced value |", "|---|---|---|---|"]
    section = None
    for r in rows:
        if r["section"] != section:
            section = r["section"]
            lines.append(f"| **{section}** | | | |")
        lines.append(f"| {r['parameter']} | {r['full']} | {r['reduced']} | {r['reason']} |")
    return "\n".join(lines)


# ------------------------------------------------------------------ FB conventions (issue 9)
#: The measurement of benchmarks/fb_conventions.py (regenerate: its `COMMAND`).
CONVENTIONS_DATA = Path(__file__).resolve().parents[1] / "experiments" / "data" / "fb_conventions.json"


def summarise_conventions(data: dict) -> dict:
    """Per (arm, k, gamma): n, mean and sd over seeds of success, random success, coverage and
    the stable rank of F B^T; the decision rule for the reduced profile's conventions and
    issue 9's done-when check (both written in benchmarks/fb_conventions.py before the
    numbers were seen)."""
    rows = data["runs"]
    cells = []
    for arm in ("legacy", "new"):
        for k in data["ks"]:
            for g in data["gammas"]:
                sel = [r for r in rows if r["arm"] == arm and r["k"] == k and r["gamma"] == g]
                cell = {"arm": arm, "k": k, "gamma": g, "n": len(sel),
                        "diverged": sum(bool(r["diverged"]) for r in sel)}
                for key in ("success_rate", "random_success_rate", "coverage", "stable_rank"):
                    v = [r[key] for r in sel if r[key] is not None]
                    cell[key] = float(np.mean(v)) if v else None
                    cell[key + "_sd"] = float(np.std(v, ddof=1)) if len(v) > 1 else None
                cells.append(cell)

    def success(arm, k, g):
        return [r["success_rate"] for r in rows if r["arm"] == arm and r["k"] == k and r["gamma"] == g]

    g0, kmax, kmin = data["gammas"][0], max(data["ks"]), min(data["ks"])
    a, b = success("legacy", kmax, g0), success("new", kmax, g0)
    ci = stats.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    legacy_better = bool(ci.low > 0)
    new = {c["k"]: c for c in cells if c["arm"] == "new" and c["gamma"] == g0}
    margin_k1 = new[kmax]["success_rate"] - new[kmin]["success_rate"]
    margin_random = new[kmax]["success_rate"] - new[kmax]["random_success_rate"]
    return {
        "cells": cells,
        "reduced_choice": {
            "metric": f"mean success at k = {kmax}, gamma {g0:g}, {len(a)} seeds",
            "legacy_minus_new": float(np.mean(a) - np.mean(b)), "welch_ci95": [float(ci.low), float(ci.high)],
            "legacy_better": legacy_better, "choice": "legacy" if legacy_better else "new",
        },
        "done_when": {"k10_minus_k1": margin_k1, "k10_minus_random": margin_random,
                      "holds": bool(margin_k1 >= 0.2 and margin_random >= 0.15)},
    }


def load_conventions_measurement(path=CONVENTIONS_DATA) -> dict | None:
    """The committed measurement (JSON), or None if it was never run."""
    path = Path(path)
    return json.loads(path.read_text()) if path.exists() else None


def conventions_table(measurement: dict | None = None) -> list[dict]:
    """Rows {field, what, choice, source, full, reduced, reduced_reason}: every FB convention
    field of the trainer's config with every choice and its source, read from the field
    metadata (fb_core/train/config.py), the full and the reduced profile's values, and the
    recorded reason for the reduced one."""
    import dataclasses

    from fb_core.train.config import TrainConfig, make_config

    full, reduced = make_config("full"), make_config("reduced")
    rows = []
    for f in dataclasses.fields(TrainConfig):
        if "convention" not in f.metadata:
            continue
        for choice, source in f.metadata["choices"].items():
            rows.append({"field": f.name, "what": f.metadata["convention"], "choice": choice, "source": source,
                         "full": getattr(full, f.name) == choice, "reduced": getattr(reduced, f.name) == choice,
                         "reduced_reason": REDUCED.conventions})
    return rows


def conventions_markdown(rows=None) -> str:
    rows = rows if rows is not None else conventions_table()
    lines = ["| field | choice | source | full | reduced |", "|---|---|---|---|---|"]
    last = None
    for r in rows:
        name = f"`{r['field']}`" if r["field"] != last else ""
        last = r["field"]
        lines.append(f"| {name} | `{r['choice']}` | {r['source']} | {'yes' if r['full'] else ''} | "
                     f"{'yes' if r['reduced'] else ''} |")
    full_why = FULL.conventions
    if rows and (full_why or rows[0]["reduced_reason"]):
        lines += ["", f"Full profile: {full_why}", "", f"Reduced profile: {rows[0]['reduced_reason']}"]
    return "\n".join(lines)


def conventions_effect_markdown(measurement: dict | None = None) -> str:
    """The measured effect of all legacy conventions together against the new defaults (the
    committed measurement; every number read from its JSON)."""
    m = measurement if measurement is not None else load_conventions_measurement()
    if m is None:
        return "(no measurement committed: run `python benchmarks/fb_conventions.py`)"
    s = m["summary"]
    lines = ["| conventions | k | gamma | success | random (held k) | coverage | stable rank of F B^T | diverged |",
             "|---|---|---|---|---|---|---|---|"]

    def f(x, sd=None):
        if x is None:
            return "n/a"
        return f"{x:.3f}" + (f" ± {sd:.3f}" if sd is not None else "")

    for c in s["cells"]:
        lines.append(f"| {c['arm']} | {c['k']} | {c['gamma']:g} | {f(c['success_rate'], c['success_rate_sd'])} | "
                     f"{f(c['random_success_rate'])} | {f(c['coverage'], c['coverage_sd'])} | "
                     f"{f(c['stable_rank'], c['stable_rank_sd'])} | {c['diverged']}/{c['n']} |")
    rc, dw = s["reduced_choice"], s["done_when"]
    legacy = [r for r in m["runs"] if r["arm"] == "legacy"]
    from_store = sum(r.get("source", "").startswith("version-1 store") for r in legacy)
    lines += ["", f"Mean ± sd over seeds {m['seeds']} ({m['profile']} profile, commit {m['commit']}, "
                  f"`{m['command']}`). Legacy runs: {from_store} of {len(legacy)} read from a run store of "
                  f"version 1 (the same numbers as the legacy options), the others trained by the command.",
              f"Reduced profile's choice ({rc['metric']}): legacy - new = {rc['legacy_minus_new']:.3f}, "
              f"Welch 95 % interval [{rc['welch_ci95'][0]:.3f}, {rc['welch_ci95'][1]:.3f}] -> {rc['choice']}.",
              f"Issue 9's done-when on the new conventions at gamma {m['gammas'][0]:g}: k = 10 - k = 1 = "
              f"{dw['k10_minus_k1']:.3f} (needs >= 0.2), k = 10 - random = {dw['k10_minus_random']:.3f} "
              f"(needs >= 0.15): {'holds' if dw['holds'] else 'does not hold'}."]
    return "\n".join(lines)
