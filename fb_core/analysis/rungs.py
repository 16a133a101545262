"""Which rung of the budget ladder a page leads with: the longest one whose runs it needs are
all in the store (the book imports every committed results bundle), so that the default book
shows the strongest evidence it has, with the rung it regenerated (the book's profile) beside
it."""

from __future__ import annotations

from fb_core.analysis.schema import updates_text
from fb_core.experiments.figures import figure_label, profile_runs
from fb_core.experiments.profiles import LADDER, get_profile


def complete_for(rung: str, labels, store=None) -> bool:
    """Whether every run of the figures `labels` of profile `rung` is complete in the store
    (and the rung has runs for them). A rung trained in slices (``Profile.slices``) counts for
    a page once the slices holding that page's runs are in, whatever its other slices: the
    coverage page leads with the long rung once its slice long-8 is committed, the return page
    once every slice of its points is. A page never draws a figure with some of its points
    missing."""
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


def page_leads(profile, store=None) -> list[dict]:
    """The rungs the paper's figure pages lead with (``lead_rung`` of each figure of the paper
    that has training runs), strongest first, the book's `profile` last where no page leads
    with it: [{rung, figures (the paper's numbers, "Fig. 4", ...)}]. The first is the strongest
    rung whose runs of some figure are all in the store: what a page about every figure (the
    hyperparameters page) leads with."""
    from fb_core.experiments.figures import FIGURES, PAPER_NUMBERS

    prof = get_profile(profile).name
    by: dict = {}
    for label in FIGURES:
        if label in PAPER_NUMBERS and profile_runs(prof, [label]):
            by.setdefault(lead_rung(label, prof, store), []).append(PAPER_NUMBERS[label])
    by.setdefault(prof, [])
    order = sorted(by, key=lambda r: LADDER.index(r) if r in LADDER else -1, reverse=True)
    return [{"rung": r, "figures": sorted(set(by[r]), key=lambda f: (f.split()[0], int(f.split()[-1])))} for r in order]


def rungs_so_far(labels, lead: str, store=None) -> list[dict]:
    """The sliced rungs of the ladder above `lead` (the rung a page leads with) that hold some,
    not all, of the runs of the figures `labels` in the store: for each {rung, rows (the
    figures' table of its complete runs), total (the figures' runs in the rung), slices (the
    slices those runs come from)}. What a page draws beside its lead figure: the strongest data
    it has, the points it lacks named by the slices still to train."""
    from fb_core.analysis.tables import figure_table
    from fb_core.experiments.slices import slice_of

    labels = [labels] if isinstance(labels, str) else list(labels)
    out = []
    for rung in LADDER[LADDER.index(lead) + 1 :] if lead in LADDER else []:
        prof = get_profile(rung)
        if not prof.slices:
            continue
        reqs = profile_runs(rung, [figure_label(x) for x in labels])
        rows = [r for label in labels for r in figure_table(label, rung, store=store)]
        rows = list({r["run_id"]: r for r in rows}.values())
        if not rows or len(rows) == len(reqs):
            continue
        have = {r["run_id"] for r in rows}
        slices = sorted({slice_of(prof, q) for q in reqs if q.run_id in have}, key=str)
        out.append({"rung": rung, "rows": rows, "total": len(reqs), "slices": slices})
    return out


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
    return {"rung": rung, "runs": len(runs), "updates": [u for u, _ in steps.most_common()], "seeds": sorted(seeds)}


#: The paper's budget per run: 1e6 updates, F at lr 1e-5, B and the actor at 1e-6 (the full
#: profile's defaults, fb_core.train.config).
def paper_budget() -> dict:
    from fb_core.experiments.figures import resolve

    cfg = resolve(get_profile("full"), {}, 0)
    return {"updates": int(cfg["steps"]), **{n: float(cfg[n]) for n in ("lr_f", "lr_b", "lr_actor")}}


def step_budget(rung: str, labels=None) -> dict:
    """Learning rate x updates of a rung's most common run length, per network, beside the
    paper's: {'updates', 'percent', 'lr_f': (ours, paper's), 'lr_b': ..., 'lr_actor': ...}.
    By step size times steps the extended rung (3e-4 x 15,000 = 4.5) is about half the
    paper's F budget (1e-5 x 1e6 = 10) and several times its B budget (1e-6 x 1e6 = 1), which
    its 1.5 % of the paper's updates hides."""
    runs = profile_runs(rung, [figure_label(x) for x in labels] if labels else None)
    paper = paper_budget()
    if not runs:
        return {}
    b = rung_budget(rung, labels)
    steps = int(b["updates"][0])
    cfg = next(r.config for r in runs if int(r.config["steps"]) == steps)
    out = {"updates": steps, "percent": 100.0 * steps / paper["updates"]}
    for n in ("lr_f", "lr_b", "lr_actor"):
        out[n] = (float(cfg[n]) * steps, paper[n] * paper["updates"])
    return out


def _pct(p: float) -> str:
    return f"{p:.2g} %" if p < 10 else f"{p:.0f} %"


def step_text(rung: str, labels=None) -> str:
    """'1.5 % of the paper's updates; lr x updates: F 4.5 (paper 10), B 4.5 (paper 1), actor
    4.5 (paper 1)'."""
    sb = step_budget(rung, labels)
    if not sb:
        return ""
    parts = ", ".join(
        f"{name} {sb[key][0]:.3g} (paper {sb[key][1]:.3g})"
        for name, key in (("F", "lr_f"), ("B", "lr_b"), ("actor", "lr_actor"))
    )
    return f"{_pct(sb['percent'])} of the paper's updates per run; lr x updates: {parts}"


def rung_text(rung: str, labels=None) -> str:
    """'the extended rung: 15,000 updates per run, 3 seeds per point, 58 runs (1.5 % of the
    paper's updates per run; lr x updates: F 4.5 (paper 10), ...)'."""
    b = rung_budget(rung, labels)
    if not b["runs"]:
        return f"the {rung} rung: no runs"
    ups = b["updates"]
    upd = f"{updates_text(ups[0])} updates per run" + (
        f" (some runs {', '.join(updates_text(u) for u in ups[1:])})" if len(ups) > 1 else ""
    )
    seeds = "/".join(map(str, b["seeds"]))
    return f"the {rung} rung: {upd}, {seeds} seeds per point, {b['runs']} runs ({step_text(rung, labels)})"


def ladder_rows(store=None) -> list[dict]:
    """One row per rung of the ladder: its runs, updates per run, seeds per point, the share
    of the paper's updates and lr x updates, its committed bundles (slices), how many of its
    runs are complete in the store, and the measured cost of training it here."""
    from fb_core.experiments.slices import bundle_path, slice_names
    from fb_core.experiments.store import RunStore

    store = RunStore.of(store)
    rows = []
    for rung in LADDER:
        prof = get_profile(rung)
        runs = profile_runs(rung)
        b = rung_budget(rung)
        names = slice_names(prof) or [prof.name]
        committed = [n for n in names if bundle_path(n).is_file()]
        rate = prof.throughput("cpu")
        todo = sum(int(r.config["steps"]) for r in runs)
        if rate and prof.slices:  # each slice at its own rate, on the critical path of its populations
            from fb_core.experiments.slices import slice_status

            hours = sum(sl["hours"] for sl in slice_status(prof, store, rate))
        elif rate:
            from fb_core.experiments.executors import wall_seconds

            hours = (
                wall_seconds([r.config for r in runs], rate.agent_updates_per_s, rate.workers, prof.max_population)
                / 3600
            )
        else:
            hours = None
        rows.append(
            {
                "rung": rung,
                "runs": len(runs),
                "updates": b["updates"],
                "seeds": b["seeds"],
                "budget": step_text(rung),
                "bundles": names,
                "committed": committed,
                "complete": sum(store.is_complete(r.run_id) for r in runs),
                "agent_updates": todo,
                "cpu_hours": hours,
            }
        )
    return rows
