"""tab:hyperparameters, generated from the code: the full profile's resolved configuration
(the paper's table), beside the reduced profile's, with the reason for every deviation
(``fb_core.experiments.profiles.REDUCED.reasons``). Values are read from the trainer's
resolved configs and the profiles' run lists, so the table cannot drift from what runs.
A test checks that every deviation has a reason and every reason a deviation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from fb_core.analysis.stats import welch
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
    ("Seeds", "seeds"),
    ("k values (Four-Rooms)", "k values"),
    ("d values (Four-Rooms)", "d values"),
    ("Nominal gamma values (Four-Rooms)", "gamma values"),
    ("Environments", "environments"),
    ("Image runs", "image runs"),
    ("Runs", "runs"),
    ("Agent-updates in all", "agent updates"),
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


def hyperparameter_table(
    full: Profile = FULL, reduced: Profile = REDUCED, backend: Backend = DEFAULT_BACKEND
) -> list[dict]:
    """Rows {section, parameter, field, full, reduced, reason}: the paper's rows, then every
    other field of the trainer's config, then the sweep. `reason` is '' where equal."""
    fv, rv = _values(full, backend), _values(reduced, backend)
    listed = {f for _, f in PAPER_ROWS}
    per_run = ("env", "obs", "k", "gamma", "seed")  # vary within a profile: see the sweep rows
    other = [
        (name, name)
        for name in fv
        if name not in listed and name in rv and name not in per_run and name not in dict(SWEEP_ROWS).values()
    ]
    rows = []
    for section, entries in (("paper table", PAPER_ROWS), ("other settings", other), ("sweep", SWEEP_ROWS)):
        for label, key in entries:
            f, r = _fmt(fv[key]), _fmt(rv[key])
            reason = ""
            if f != r:
                reason = (
                    reduced.reasons.get(key)
                    or reduced.reasons.get(key.removesuffix("_image"))
                    or "(no reason recorded)"
                )
            rows.append(
                {"section": section, "parameter": label, "field": key, "full": f, "reduced": r, "reason": reason}
            )
    return rows


def hyperparameter_sections(profile="reduced", backend: Backend = DEFAULT_BACKEND) -> dict:
    """{section: [{parameter, full (the paper), <profile's name>, why}]}: the rows of
    ``hyperparameter_table`` of the full profile against `profile` (the reduced one for the
    full book), one HTML table per section."""
    from fb_core.experiments.profiles import get_profile

    prof = get_profile(profile)
    other = REDUCED if prof.name == FULL.name else prof
    out: dict = {}
    for r in hyperparameter_table(FULL, other, backend):
        out.setdefault(r["section"], []).append(
            {"parameter": r["parameter"], "full (the paper)": r["full"], other.name: r["reduced"], "why": r["reason"]}
        )
    return out


# ------------------------------------------------------------------ FB conventions
#: The measurement of benchmarks/fb_conventions.py, made with the version-1 code paths before the
#: one-path update retired them (its command runs at the commit recorded in the JSON).
CONVENTIONS_DATA = Path(__file__).resolve().parents[1] / "experiments" / "data" / "fb_conventions.json"


def summarise_conventions(data: dict) -> dict:
    """Per (arm, k, gamma): n, mean and sd over seeds of success, random success, coverage and
    the stable rank of F B^T; the decision rule for the reduced profile's conventions and
    the acceptance check of the new conventions (both written in benchmarks/fb_conventions.py, at the JSON's commit,
    before the numbers were seen)."""
    rows = data["runs"]
    cells = []
    for arm in ("legacy", "new"):
        for k in data["ks"]:
            for g in data["gammas"]:
                sel = [r for r in rows if r["arm"] == arm and r["k"] == k and r["gamma"] == g]
                cell = {
                    "arm": arm,
                    "k": k,
                    "gamma": g,
                    "n": len(sel),
                    "diverged": sum(bool(r["diverged"]) for r in sel),
                }
                for key in ("success_rate", "random_success_rate", "coverage", "stable_rank"):
                    v = [r[key] for r in sel if r[key] is not None]
                    cell[key] = float(np.mean(v)) if v else None
                    cell[key + "_sd"] = float(np.std(v, ddof=1)) if len(v) > 1 else None
                cells.append(cell)

    def success(arm, k, g):
        return [r["success_rate"] for r in rows if r["arm"] == arm and r["k"] == k and r["gamma"] == g]

    g0, kmax, kmin = data["gammas"][0], max(data["ks"]), min(data["ks"])
    a, b = success("legacy", kmax, g0), success("new", kmax, g0)
    w = welch(a, b)  # Welch's two-sided 95 % interval, the rules' own computation (fb_core.analysis.stats.welch)
    legacy_better = bool(w["lower"] > 0)
    new = {c["k"]: c for c in cells if c["arm"] == "new" and c["gamma"] == g0}
    margin_k1 = new[kmax]["success_rate"] - new[kmin]["success_rate"]
    margin_random = new[kmax]["success_rate"] - new[kmax]["random_success_rate"]
    return {
        "cells": cells,
        "reduced_choice": {
            "metric": f"mean success at k = {kmax}, gamma {g0:g}, {len(a)} seeds",
            "legacy_minus_new": float(np.mean(a) - np.mean(b)),
            "welch_ci95": [w["lower"], w["upper"]],
            "legacy_better": legacy_better,
            "choice": "legacy" if legacy_better else "new",
        },
        "done_when": {
            "k10_minus_k1": margin_k1,
            "k10_minus_random": margin_random,
            "holds": bool(margin_k1 >= 0.2 and margin_random >= 0.15),
        },
    }


def load_conventions_measurement(path=CONVENTIONS_DATA) -> dict | None:
    """The committed measurement (JSON), or None if it was never run."""
    path = Path(path)
    return json.loads(path.read_text()) if path.exists() else None


def conventions_table(measurement: dict | None = None) -> list[dict]:
    """Rows {field, what, choice, source, retired, full, reduced, reduced_reason}: every FB
    convention field of the trainer's config with every documented choice and its source,
    read from the field metadata (fb_core/train/config.py; `retired`: the choice's code left
    the trainer), the full and the reduced profile's values, and the recorded reason for the
    reduced one."""
    import dataclasses

    from fb_core.train.config import TrainConfig, make_config

    full, reduced = make_config("full"), make_config("reduced")
    rows = []
    for f in dataclasses.fields(TrainConfig):
        if "convention" not in f.metadata:
            continue
        for choice, source in f.metadata["choices"].items():
            rows.append(
                {
                    "field": f.name,
                    "what": f.metadata["convention"],
                    "choice": choice,
                    "source": source,
                    "retired": choice in f.metadata["retired"],
                    "full": getattr(full, f.name) == choice,
                    "reduced": getattr(reduced, f.name) == choice,
                    "reduced_reason": REDUCED.conventions,
                }
            )
    return rows


def conventions_display(rows=None) -> tuple[list[dict], list[str]]:
    """The conventions table as display rows {field, choice, source, full, <profile>} (the
    field named once, on its first choice) and the sentences saying why each profile uses
    its conventions."""
    rows = rows if rows is not None else conventions_table()
    out, last = [], None
    for r in rows:
        out.append(
            {
                "field": r["field"] if r["field"] != last else "",
                "choice": r["choice"] + (" (retired)" if r["retired"] else ""),
                "source": r["source"],
                "full": "yes" if r["full"] else "",
                "reduced": "yes" if r["reduced"] else "",
            }
        )
        last = r["field"]
    notes = []
    if FULL.conventions:
        notes.append(f"Full profile: {FULL.conventions}.")
    if rows and rows[0]["reduced_reason"]:
        notes.append(f"Reduced profile: {rows[0]['reduced_reason']}.")
    return out, notes


#: The measured metrics and their column names in the effect table.
EFFECT_METRICS = {
    "success_rate": "success",
    "random_success_rate": "random",
    "coverage": "coverage",
    "stable_rank": "stable rank",
}


def conventions_effect(measurement: dict | None = None) -> tuple[list[dict], list[str]]:
    """The measured effect of all legacy conventions together against the new defaults (the
    committed measurement, every number read from its JSON): per (conventions, k, gamma) the
    seeds, diverged runs, and each metric's mean over the seeds with its seed interval
    (fb_core.analysis.intervals), and the sentences of the two decisions written before the
    numbers were seen (columns: arm (legacy: version 1's conventions; new), k, gamma, diverged and
    EFFECT_METRICS' names).
    ([], [why]) when no measurement is committed."""
    from fb_core.analysis.intervals import describe_rule, summarise

    m = measurement if measurement is not None else load_conventions_measurement()
    if m is None:
        return [], ["no measurement committed (benchmarks/fb_conventions.py, at the commit before the one-path update)"]
    runs = m["runs"]
    rows: dict = {}
    ns = []
    for metric in EFFECT_METRICS:
        for a in summarise(runs, ["arm", "k", "gamma"], metric):
            key = (a["arm"], a["k"], a["gamma"])
            sel = [r for r in runs if (r["arm"], r["k"], r["gamma"]) == key]
            row = rows.setdefault(
                key,
                {
                    "arm": a["arm"],
                    "k": a["k"],
                    "gamma": a["gamma"],
                    "diverged": f"{sum(bool(r['diverged']) for r in sel)} of {len(sel)}",
                },
            )
            row[EFFECT_METRICS[metric]] = a
            ns.append(a["n"])
    rc, dw = m["summary"]["reduced_choice"], m["summary"]["done_when"]
    legacy = [r for r in runs if r["arm"] == "legacy"]
    from_store = sum(r.get("source", "").startswith("version-1 store") for r in legacy)
    notes = [
        f"Seeds {', '.join(map(str, m['seeds']))} ({m['profile']} profile, commit {m['commit']}, "
        f"command: {m['command']}); interval: {describe_rule(ns)}. "
        f"Legacy runs: {from_store} of {len(legacy)} read from "
        "a run store of version 1 (the same numbers as the legacy options), the others trained by the command.",
        f"The reduced profile's choice ({rc['metric']}): legacy - new = {rc['legacy_minus_new']:.3f}, Welch 95 % "
        f"interval [{rc['welch_ci95'][0]:.3f}, {rc['welch_ci95'][1]:.3f}], so {rc['choice']}.",
        f"The acceptance check of the new conventions at gamma {m['gammas'][0]:g}: k = 10 - k = 1 = "
        f"{dw['k10_minus_k1']:.3f} (needs >= 0.2), k = 10 - random = {dw['k10_minus_random']:.3f} (needs >= 0.15): "
        f"{'met' if dw['holds'] else 'not met'}.",
    ]
    return list(rows.values()), notes
