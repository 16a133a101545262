"""The runs behind each panel of the continuous figures, chosen in one place.

A figure page shows a figure and, under it, tables of the same numbers. Both must read the
same runs: a table that filters on fewer point columns than the figure (the input type but
not the maze, say) pools runs the figure leaves out and shows other means under the same
labels. So each continuous figure's selection is one function here, returning its panels;
the plot function (``fb_core.plots.continuous``) draws from those panels and the page's
tables are built from the same panels (``panel_table``, ``panel_columns``)::

    panels = heatmap_panels(rows, profile.figure_defaults)
    fig = heatmaps(rows, profile.figure_defaults)                  # draws panels' groups
    show_summary(panel_table(panels), panel_columns(panels), ("episodic_return",))

A ``Panel`` holds every point column it fixes, the maze and the input type included (a
profile may train the default slice on several mazes: the extended rung trains k 1, 10 and
50 on Maze beside Four-Rooms), the columns whose values make one of its groups (a bar, a
heatmap cell, a marker, a curve), and exactly the rows that match. ``panel_groups`` gives
the mean and seed interval of every group, which is what the figure draws.

``defaults`` is a profile's ``figure_defaults`` (env, obs, k, gamma, d of the default slice).
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping, Sequence

from fb_core.analysis.intervals import summarise
from fb_core.analysis.stats import select

#: The columns a table under a figure is grouped by, in this order where a panel has them (a
#: panel's fixed columns are constant in it, so grouping by them and the panel's own group
#: columns gives exactly the panel's groups).
TABLE_ORDER = ("obs", "gamma", "d", "k", "step")


@dataclass(frozen=True)
class Panel:
    """One panel of a figure: its name as in the figure's title ("(a)"), the point columns it
    holds at one value (always env and obs), the columns that make one of its groups, and the
    rows (runs, or run-and-step rows for training curves) matching ``fixed``."""

    name: str
    fixed: Mapping
    by: tuple
    rows: tuple

    def values(self, column: str) -> list:
        """The sorted distinct values of `column` among the panel's rows."""
        return sorted({r[column] for r in self.rows})

    def where(self, **more) -> list[dict]:
        """The panel's rows that also match `more` (``fb_core.analysis.stats.select``)."""
        return select(self.rows, **more)


def _panel(name: str, rows: Sequence[dict], by: Sequence[str], **fixed) -> Panel:
    return Panel(name, MappingProxyType(dict(fixed)), tuple(by), tuple(select(rows, **fixed)))


def _slice(defaults: Mapping) -> tuple[dict, float, int]:
    """(env and obs of the default slice, its gamma, its d)."""
    return {"env": defaults["env"], "obs": defaults.get("obs", "state")}, float(defaults["gamma"]), defaults["d"]


def default_rows(rows: Sequence[dict], defaults: Mapping) -> list[dict]:
    """The rows of the default slice's maze and input type (every other column free): what the
    parallel-coordinates figure draws, one line per run."""
    base, _, _ = _slice(defaults)
    return select(rows, **base)


def return_panels(rows: Sequence[dict], defaults: Mapping) -> list[Panel]:
    """fig:abtations_k_vs_z_vs_gamma: (a) every k on the default slice; (b) k and d at the
    default gamma; (c) k and gamma at the default d."""
    base, g0, d0 = _slice(defaults)
    return [
        _panel("(a)", rows, ("k",), **base, gamma=g0, d=d0),
        _panel("(b)", rows, ("k", "d"), **base, gamma=g0),
        _panel("(c)", rows, ("k", "gamma"), **base, d=d0),
    ]


def bellman_panels(rows: Sequence[dict], defaults: Mapping) -> list[Panel]:
    """fig:bellman_ablations and fig:normalized_bellman_ablations: (a) d at k = 1 and the
    default gamma; (b) gamma at k = 1 and the default d; (c) k on the default slice."""
    base, g0, d0 = _slice(defaults)
    return [
        _panel("(a)", rows, ("d",), **base, k=1, gamma=g0),
        _panel("(b)", rows, ("gamma",), **base, k=1, d=d0),
        _panel("(c)", rows, ("k",), **base, gamma=g0, d=d0),
    ]


def training_panels(curves: Sequence[dict], defaults: Mapping) -> list[Panel]:
    """fig:supplement-training, on run-and-step rows: the panels of ``bellman_panels``, each
    group one curve (its steps are the curve's points)."""
    return bellman_panels(curves, defaults)


def spectral_panels(rows: Sequence[dict], defaults: Mapping) -> list[Panel]:
    """The continuous row of fig:spectral_analysis: ("k") every k on the default slice (the
    normalised singular values, the stable rank and the entropy against k); ("gamma") every
    gamma at k = 1 and the default d (stable rank and entropy against gamma). The figure's
    letters depend on whether it draws the singular values; these names do not."""
    base, g0, d0 = _slice(defaults)
    return [
        _panel("against k", rows, ("k",), **base, gamma=g0, d=d0),
        _panel("against gamma", rows, ("gamma",), **base, k=1, d=d0),
    ]


def heatmap_panels(rows: Sequence[dict], defaults: Mapping) -> list[Panel]:
    """fig:k_z_gamma_heatmap: (a) the k x d cells at the default gamma; (b) the k x gamma cells
    at the default d."""
    base, g0, d0 = _slice(defaults)
    return [_panel("(a)", rows, ("d", "k"), **base, gamma=g0), _panel("(b)", rows, ("gamma", "k"), **base, d=d0)]


def heatmap_cells_text(panels: Sequence[Panel], rung: str | None = None, planned: Sequence[Panel] | None = None) -> str:
    """Which cells of each heatmap panel (``heatmap_panels``) were trained, in one sentence: the
    panel's cells (its own rows and k columns) and, per row value, the k it has ("d 50 at
    every k; d 25 at k = 1, 10, 50"), and why the rest are blank (hatched). `planned`: the same
    panels of every run the rung lists (``heatmap_panels`` of its run configurations), for a
    rung still in training: its cells not yet in the store are counted apart, as still to train.
    `rung` names the rung at the sentence's start."""
    parts, blank, waiting = [], 0, 0
    for n, p in enumerate(panels):
        axis = p.by[0]
        vals, ks = p.values(axis), p.values("k")
        if not vals:
            parts.append(f"panel {p.name} has no trained cell")
            continue
        have = {v: sorted({r["k"] for r in p.rows if r[axis] == v}) for v in vals}
        cells = len(vals) * len(ks)
        trained = sum(len(x) for x in have.values())
        later = 0
        if planned is not None:
            listed = {(r[axis], r["k"]) for r in planned[n].rows}
            later = sum(1 for v in vals for k in ks if k not in have[v] and (v, k) in listed)
        blank += cells - trained - later
        waiting += later
        by_ks: dict = {}
        for v in vals:
            by_ks.setdefault(tuple(have[v]), []).append(v)
        rows = []
        for got, vs in sorted(by_ks.items(), key=lambda kv: (-len(kv[0]), kv[1])):
            where = (
                "at every k"
                if len(got) == len(ks)
                else f"at k = {got[0]} only"
                if len(got) == 1
                else "at k = " + ", ".join(map(str, got))
            )
            rows.append(f"{axis} {', '.join(f'{v:g}' for v in vs)} {where}")
        parts.append(
            f"panel {p.name} has {trained} of its {cells} cells trained ({'; '.join(rows)})"
            + (f", {later} more in slices still to train" if later else "")
        )
    text = "; ".join(parts)
    text = (f"In the {rung} rung, " + text if rung else text[0].upper() + text[1:]) + "."
    if blank:
        text += (
            " A hatched cell was not trained: a rung trains the points of its studies (the k sweep on the "
            "default slice, d and gamma at a few k; the hyperparameters page lists them), not the paper's full "
            "grid, and each panel keeps only the rows and columns it trained."
        )
    if waiting:
        text += " A cell still to train is hatched too until its slice is committed."
    return text


def extra_panels(rows: Sequence[dict], defaults: Mapping) -> list[Panel]:
    """fig:ablations_extra: (a) state and image inputs side by side at the default gamma and d,
    at each k with image runs there (the panel exists only where there are some); (b) every
    (gamma, k) pair at the default d with state inputs (placed at its effective horizon)."""
    base, g0, d0 = _slice(defaults)
    env = base["env"]
    out = []
    both = select(rows, env=env, gamma=g0, d=d0)
    images = [r for r in both if r["obs"] == "pixels"]
    if images:
        # one budget: the image runs' longest, and the state runs trained at it (the long rung trains state runs at
        # the image runs' updates and batch for this panel, beside its own at 45,000)
        steps = max(r["steps"] for r in images)
        ks = {r["k"] for r in images if r["steps"] == steps}
        fixed = {"env": env, "gamma": g0, "d": d0}
        if len({r["steps"] for r in both}) > 1:  # the budget is a column of the table where it is not the only one
            fixed["steps"] = steps
        out.append(
            Panel(
                "(a)",
                MappingProxyType(fixed),
                ("k", "obs"),
                tuple(r for r in both if r["k"] in ks and r["steps"] == steps and r["obs"] in ("state", "pixels")),
            )
        )
    state = select(rows, **base, d=d0)
    out.append(_panel("(b)", rows, ("gamma", "k"), **base, d=d0, **_main_steps(state)))
    return out


def _main_steps(rows: Sequence[dict]) -> dict:
    """{"steps": the most common updates per run among `rows`} where they hold several (the long rung's state
    runs at 45,000 and, for Fig. 6 (a) alone, at the image runs' 30,000), else {} (every row)."""
    from collections import Counter

    counts = Counter(r["steps"] for r in rows)
    if len(counts) < 2:
        return {}
    return {"steps": max(counts, key=lambda s: (counts[s], s))}


def coverage_panels(rows: Sequence[dict]) -> list[Panel]:
    """fig:coverage: one figure per maze (the panel is named by it), one scatter per run; a
    group is a k, with any other point column that varies within the maze (the updates of
    runs at equal base steps, say), so that a table never pools two settings."""
    out = []
    for env in sorted({r["env"] for r in rows}):
        mine = select(rows, env=env)
        vary = [c for c in ("obs", "gamma", "d", "steps") if len({r[c] for r in mine}) > 1]
        out.append(_panel(env, rows, ("k", *vary), env=env))
    return out


def ladder_panels(curves: Sequence[dict], defaults: Mapping) -> list[Panel]:
    """The ladder of training curves: the default slice, one curve per profile and k."""
    base, g0, d0 = _slice(defaults)
    return [_panel("", curves, ("profile", "k"), **base, gamma=g0, d=d0)]


def panel(panels: Sequence[Panel], name: str) -> Panel | None:
    """The panel called `name`, None when the figure has none (e.g. no image runs)."""
    return next((p for p in panels if p.name == name), None)


def figure_rows(panels: Sequence[Panel]) -> list[dict]:
    """Every row some panel draws, once each (in the panels' order): the figure's data, for its
    caption (runs, seeds) and its CSV."""
    seen, out = set(), []
    for p in panels:
        for r in p.rows:
            if id(r) not in seen:
                seen.add(id(r))
                out.append(r)
    return out


def panel_table(panels: Sequence[Panel]) -> list[dict]:
    """The panels' rows, each with a ``panel`` column naming its panel (a run two panels draw
    appears once per panel), for a table grouped by ``panel_columns``."""
    return [{**r, "panel": p.name} for p in panels for r in p.rows]


def panel_columns(panels: Sequence[Panel], extra: Sequence[str] = ()) -> list[str]:
    """The columns that group ``panel_table`` into exactly the panels' groups: ``panel``, then
    every group or fixed column of some panel in TABLE_ORDER (env left out: one per figure),
    then any group column outside that order (``profile``), then `extra`."""
    cols = {c for p in panels for c in (*p.by, *p.fixed)} - {"env"}
    if not any("obs" in p.by for p in panels):
        cols.discard("obs")  # one input type throughout: no column for it
    ordered = [c for c in TABLE_ORDER if c in cols]
    ordered += sorted(cols - set(ordered))
    return ["panel", *ordered, *[c for c in extra if c not in ordered]]


def panel_groups(panels: Sequence[Panel], metric: str) -> list[dict]:
    """Each panel's groups (``Panel.by``) with the mean and seed interval of `metric`
    (``fb_core.analysis.intervals.summarise``), the panel's name and fixed columns: what the
    figure draws, one dict per bar, cell, marker or curve point."""
    out = []
    for p in panels:
        for agg in summarise(p.rows, p.by, metric):
            if agg["n"]:
                out.append({"panel": p.name, **p.fixed, **agg})
    return out
