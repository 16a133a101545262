"""tab:hyperparameters, generated from the code: the full profile's resolved configuration
(the paper's table), beside the reduced profile's, with the reason for every deviation
(``fb_core.experiments.profiles.REDUCED.reasons``). Values are read from the trainer's
resolved configs and the profiles' run lists, so the table cannot drift from what runs.
A test checks that every deviation has a reason and every reason a deviation."""

from __future__ import annotations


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
