"""Which rung of the budget ladder a page leads with: the longest one whose runs it needs are
all in the store (the book imports every committed results bundle), so that the default book
shows the strongest evidence it has, with the rung it regenerated (the book's profile) beside
it."""

from __future__ import annotations

from fb_core.experiments.figures import figure_label, profile_runs
from fb_core.experiments.profiles import LADDER, get_profile


def complete_for(rung: str, labels, store=None) -> bool:
    """Whether every run of the figures `labels` of profile `rung` is complete in the store
    (and the rung has runs for them)."""
    from fb_core.analysis.tables import missing_runs

    labels = [figure_label(x) for x in labels]
    return bool(profile_runs(rung, labels)) and not missing_runs(store, rung, labels)


def lead_rung(labels, profile, store=None) -> str:
    """The rung a page about the figures `labels` leads with: the longest rung of the ladder
    whose runs of those figures are all in the store; the book's `profile` when no longer rung
    is (a full-profile book leads with itself)."""
    labels = [labels] if isinstance(labels, str) else list(labels)
    prof = get_profile(profile).name
    best = prof
    for rung in LADDER:
        if LADDER.index(rung) > (LADDER.index(prof) if prof in LADDER else -1) and complete_for(rung, labels, store):
            best = rung
    return best


def rung_budget(rung: str, labels=None) -> dict:
    """The budget of a rung's runs (of `labels`): updates per run (most common first), seeds per
    point, runs."""
    from collections import Counter

    runs = profile_runs(rung, [figure_label(x) for x in labels] if labels else None)
    steps = Counter(r.config["steps"] for r in runs)
    seeds = Counter()
    points = {}
    for r in runs:
        key = tuple(sorted((k, v) for k, v in r.config.items() if k != "seed"))
        points.setdefault(key, set()).add(r.config["seed"])
    for s in points.values():
        seeds[len(s)] += 1
    return {"rung": rung, "runs": len(runs), "updates": [u for u, _ in steps.most_common()],
            "seeds": sorted(seeds)}


def rung_text(rung: str, labels=None) -> str:
    """'the extended rung: 15,000 updates per run, 3 seeds per point, 58 runs'."""
    b = rung_budget(rung, labels)
    if not b["runs"]:
        return f"the {rung} rung: no runs"
    ups = b["updates"]
    upd = f"{int(ups[0]):,} updates per run" + (f" (some runs {', '.join(f'{int(u):,}' for u in ups[1:])})"
                                                 if len(ups) > 1 else "")
    seeds = "/".join(map(str, b["seeds"]))
    return f"the {rung} rung: {upd}, {seeds} seeds per point, {b['runs']} runs"
