"""Where a profile departs from the paper, page by page: the settings of a figure's runs
against the same figure's runs in the full profile (the paper's settings), with the reason
recorded in the profile data (``Profile.reasons``), and, from the runs themselves, how far FB
is above the random-action baseline (uniform random actions held k steps, on the same
evaluation episodes) at each k: where FB sits at that level, the figure shows repetition's
exploration, not what the representation learned.

Every value is read from the resolved configurations (``fb_core.experiments.figures``) and
the run rows; nothing is typed here but the names of the settings.
"""

from __future__ import annotations

from fb_core.experiments.backend import DEFAULT_BACKEND, Backend
from fb_core.experiments.figures import figure_label, profile_runs
from fb_core.experiments.profiles import FULL, get_profile

#: The settings compared, in order of how much they matter to a reader of the continuous
#: figures (the intro lists the first five): the budget, the seeds, the optimiser, the network,
#: then the data-derived random-action level, the embedding, the grids.
#: (key, what, reason keys in Profile.reasons)
SETTINGS = (
    ("steps", "gradient updates per run", ("steps",)),
    ("seeds", "seeds per point", ("seeds",)),
    ("lr", "learning rates (F, B, actor)", ("lr_f", "lr_b", "lr_actor")),
    ("hidden", "hidden width of F, B and the actor", ("hidden",)),
    ("random", "FB above random actions held k steps (success rate)", ()),
    ("d", "embedding dimension d of the default slice", ("d",)),
    ("k", "k values trained", ("k values",)),
    ("batch_size", "batch size (state inputs)", ("batch_size",)),
)
#: How many departures the intro lists.
TOP = 5


def _fmt(values) -> str:
    values = sorted(set(values))
    return ", ".join(f"{v:g}" if isinstance(v, float) else f"{v:,}" if isinstance(v, int) else str(v) for v in values)


def _configs(profile, label, backend):
    labels = [figure_label(label)] if label else None
    return [r.config for r in profile_runs(profile, labels, backend)]


#: Settings compared on the state-input runs only (image runs have their own batch size).
_STATE_ONLY = ("lr", "hidden", "batch_size")


def _setting(key: str, configs: list, defaults: dict) -> str | None:
    """A setting of a figure's runs as text, None when the figure has no runs."""
    if not configs:
        return None
    state = [c for c in configs if c["env"] == defaults["env"] and c["obs"] == "state"]
    if key in _STATE_ONLY:
        configs = [c for c in configs if c["obs"] == "state"] or configs
    if key == "steps":
        return _fmt(c["steps"] for c in configs)
    if key == "seeds":
        per_point: dict = {}
        for c in configs:
            point = tuple((k, v) for k, v in sorted(c.items()) if k != "seed")
            per_point.setdefault(point, set()).add(c["seed"])
        ns = sorted({len(s) for s in per_point.values()})
        return f"{ns[0]}" if len(ns) == 1 else f"{ns[0]} to {ns[-1]}"
    if key == "lr":
        return " / ".join(_fmt(c[f] for c in configs) for f in ("lr_f", "lr_b", "lr_actor"))
    if key == "d":
        return f"{defaults['d']}"
    if key == "k":
        return _fmt(c["k"] for c in (state or configs))
    return _fmt(c[key] for c in configs)


def random_level(rows, defaults: dict) -> list[dict]:
    """Per k on the default slice (default maze, state inputs, default gamma and d): the mean
    over seeds of FB's success rate, of the random baseline's and their difference."""
    from fb_core.analysis.stats import select

    sel = select(
        [r for r in rows if r.get("env") == defaults["env"] and r.get("obs") == "state"],
        gamma=float(defaults["gamma"]),
        d=defaults["d"],
    )
    out = []
    for k in sorted({r["k"] for r in sel}):
        pts = [
            r
            for r in select(sel, k=k)
            if isinstance(r.get("success_rate"), (int, float))
            and isinstance(r.get("random_success_rate"), (int, float))
        ]
        if pts:
            fb = sum(r["success_rate"] for r in pts) / len(pts)
            rnd = sum(r["random_success_rate"] for r in pts) / len(pts)
            out.append({"k": k, "seeds": len(pts), "fb": fb, "random": rnd, "above": fb - rnd})
    return out


def _why(profile, keys) -> str:
    """The profile's recorded reason, to its first sentence (the hyperparameters page has all)."""
    for k in keys:
        text = profile.reasons.get(k)
        if text:
            first = text.split(". ")[0].rstrip(".")
            return first + "."
    return ""


def departures(profile, label: str | None = None, rows=None, backend: Backend = DEFAULT_BACKEND) -> list[dict]:
    """Rows {key, what, paper, here, why} where the profile's runs of figure `label` (every
    figure with None) differ from the full profile's, in the order of SETTINGS; with `rows`
    (the figure's run rows), the random-action level per k (the paper reports none)."""
    prof = get_profile(profile)
    if prof.name == FULL.name:
        return []
    mine, paper = _configs(prof, label, backend), _configs(FULL, label, backend)
    out = []
    for key, what, reason_keys in SETTINGS:
        if key == "random":
            level = random_level(rows or [], prof.figure_defaults)
            if level:
                here = ", ".join(f"k={x['k']}: {x['fb']:.2f} vs {x['random']:.2f} ({x['above']:+.2f})" for x in level)
                out.append(
                    {
                        "key": key,
                        "what": what,
                        "paper": "not reported",
                        "here": f"mean over seeds, FB vs random (difference): {here}",
                        "why": "uniform random actions held k steps, on the same evaluation episodes: what "
                        "repetition reaches without a representation",
                    }
                )
            continue
        here, there = _setting(key, mine, prof.figure_defaults), _setting(key, paper, FULL.figure_defaults)
        if here is None or there is None or here == there:
            continue
        out.append({"key": key, "what": what, "paper": there, "here": here, "why": _why(prof, reason_keys)})
    return out
