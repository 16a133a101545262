"""What a policy that climbs a Q map meets: the cover figures' "Paper / Here" (fig:cover_full).

The paper reads its cover figure as a statement about the Q landscape: with temporal
abstraction the Q values fall off smoothly away from the goal, so that a policy following Q
reaches it, while a high gamma leaves local maxima that trap it. On a map of Q over grid
cells (NaN: a wall) this is counted directly:

- local maxima: free cells whose Q exceeds that of every free 4-neighbour;
- reach: the share of free cells from which steepest ascent (move to the best free
  4-neighbour while it is higher) reaches the goal: comes within `radius` grid cells of the
  goal's cell (the discrete maps: 1, its 4-neighbours; the continuous ones: the environment's
  success distance, GOAL_TOL = 1.0, in grid cells), where it stops as an episode stops on
  success. (An ascent that passed through the goal and climbed on to a maximum beyond it
  counted as a failure before: on the trained FB maps Q's peak lies a few cells past the goal,
  and every column read 0 %.)
- whether the map's largest value lies at the goal (within the same radius).
"""

from __future__ import annotations

import math

import numpy as np

#: The paper's sentences on the cover figure (LaTeX source, appendix "SR and its Q-function for
#: discrete and continuous Four-Rooms environment").
PAPER_COVER = {
    "discrete": "In the absence of function approximation and bootstrapping all three paths lead to an overall similar "
    "result where a low-rank structure can remove the high frequency dynamical modes and create shared "
    "future topology (rooms, corridors,...) where states with similar reachability are grouped together "
    "and have similar values.",
    "continuous": "only temporal abstraction can smoothly distribute the Q values as the states move away from the "
    "goal (start marker). The policy based on increased gamma will be stuck in local maxima while the "
    "policy based on increased k can follow the Q gradients to the goal.",
}

_STEPS = ((1, 0), (-1, 0), (0, 1), (0, -1))


def goal_cell(shape, star, extent=None) -> tuple[int, int]:
    """The (row, column) of the grid cell that holds `star` (x, y), for a map drawn by
    matplotlib's imshow with origin 'lower' (pixel coordinates, or `extent` = (x0, x1, y0, y1))."""
    rows, cols = shape
    x, y = star
    if extent is None:
        return int(min(max(round(y), 0), rows - 1)), int(min(max(round(x), 0), cols - 1))
    x0, x1, y0, y1 = extent
    c = int(math.floor((x - x0) / (x1 - x0) * cols))
    r = int(math.floor((y - y0) / (y1 - y0) * rows))
    return min(max(r, 0), rows - 1), min(max(c, 0), cols - 1)


def _neighbours(q, r, c):
    for dr, dc in _STEPS:
        rr, cc = r + dr, c + dc
        if 0 <= rr < q.shape[0] and 0 <= cc < q.shape[1] and np.isfinite(q[rr, cc]):
            yield rr, cc


def q_landscape(q, goal: tuple[int, int], radius: float = 1.0) -> dict:
    """{free_cells, local_maxima, reach, max_at_goal} of a Q map (module docstring); `goal` is
    the goal's (row, column), `radius` in grid cells."""
    q = np.asarray(q, float)
    free = [(r, c) for r in range(q.shape[0]) for c in range(q.shape[1]) if np.isfinite(q[r, c])]
    near = {p for p in free if math.hypot(p[0] - goal[0], p[1] - goal[1]) <= radius + 1e-9}
    maxima = [p for p in free if all(q[p] > q[n] for n in _neighbours(q, *p))]
    reached = 0
    for p in free:
        seen = set()
        while p not in seen and p not in near:  # at the goal the episode ends: so does the ascent
            seen.add(p)
            best = max(_neighbours(q, *p), key=lambda n: q[n], default=None)
            if best is None or q[best] <= q[p]:
                break
            p = best
        reached += p in near
    top = max(free, key=lambda p: q[p]) if free else None
    return {
        "free_cells": len(free),
        "local_maxima": len(maxima),
        "reach": reached / len(free) if free else math.nan,
        "max_at_goal": bool(top in near) if top else False,
    }


def cover_landscapes(columns, goal_xy, extent=None) -> list[dict]:
    """One row per cover column (mappings or objects with title, label, q): the column, its
    setting and its ``q_landscape`` at the goal. With `extent` (a continuous map) the goal's
    radius is the environment's success distance in grid cells, else one cell."""
    from fb_core.envs.pointmaze import GOAL_TOL

    out = []
    for col in columns:
        get = (lambda k: col[k]) if isinstance(col, dict) else (lambda k: getattr(col, k))
        q = np.asarray(get("q"), float)
        radius = 1.0 if extent is None else GOAL_TOL / ((extent[1] - extent[0]) / q.shape[1])
        out.append(
            {
                "column": get("title"),
                "setting": get("label"),
                **q_landscape(q, goal_cell(q.shape, goal_xy, extent), radius),
                "grid": tuple(int(n) for n in q.shape),
                "radius_cells": float(radius),
            }
        )
    return out


def ascent_against_success(landscapes: list[dict], runs: list[dict]) -> str:
    """One computed sentence on what the continuous cover page's ascent share measures and why
    it is not the column's success rate: `landscapes` from ``cover_landscapes`` (with an
    extent), `runs` the run behind each column ({column, success_rate}). The ascent is a greedy
    walk over grid cells on Q for the figure's one goal, from every free cell; the success rate
    is the trained actor on its 50 evaluation tasks."""
    from fb_core.envs.pointmaze import GOAL_TOL

    if not landscapes:
        return ""
    rate = {r["column"]: r.get("success_rate") for r in runs}
    first = landscapes[0]
    rows, cols = first.get("grid", ("?", "?"))
    pairs = "; ".join(
        f"{r['column']} {100 * r['reach']:.0f} % of cells against "
        + (
            f"{100 * rate[r['column']]:.0f} % success"
            if isinstance(rate.get(r["column"]), float)
            else "no success rate"
        )
        for r in landscapes
    )
    return (
        f"What the ascent column measures: on this {rows} x {cols} grid of Q for the figure's one goal (the mean "
        "over four action directions), a walk from every free cell that moves to its best free 4-neighbour while "
        f"Q rises and counts as reaching the goal on coming within the success distance ({GOAL_TOL:.1f}, "
        f"{first.get('radius_cells', float('nan')):.1f} grid cells), where an episode ends; it fails at a local "
        "maximum. It is not the success rate: that is the trained actor mu(s, z) acting in continuous space on "
        "the 50 evaluation tasks (a random start and goal each, up to 1,000 base steps), not a walk over this "
        f"grid: the policy, the goals and the starts all differ. Here: {pairs}."
    )


def landscape_reading(landscapes: list[dict], kind: str) -> str:
    """One computed sentence on the cover figure's Q maps against the paper's reading of them:
    the temporal-abstraction column ("Temp. Abs.") against the baseline and, on the continuous
    maps, against the high-gamma column, by their local maxima and the share of cells whose
    steepest ascent ends at the goal. Says where the maps go against the paper (for the
    continuous maps the paper says only temporal abstraction lets the policy follow Q to the
    goal, and high gamma gets stuck in local maxima)."""
    by = {r["column"]: r for r in landscapes}
    ta, base, hg = by.get("Temp. Abs."), by.get("Baseline"), by.get("High gamma")
    if ta is None or base is None:
        return "No temporal-abstraction column beside a baseline here: the maps cannot be compared."

    def desc(r):
        maxima = "local maximum" if r["local_maxima"] == 1 else "local maxima"
        return f"{r['local_maxima']} {maxima}, {100 * r['reach']:.0f} % of cells ascending to the goal"

    fewer = ta["local_maxima"] <= base["local_maxima"]
    maxima = f"{'no more' if fewer else 'more'} local maxima than the baseline's"
    text = f"Here temporal abstraction has {desc(ta)}; the baseline {desc(base)}"
    if kind == "continuous":
        others = [("the baseline's", base)] + ([("high gamma's", hg)] if hg is not None else [])
        text += f"; high gamma {desc(hg)}" if hg is not None else ""
        beaten = [name for name, r in others if r["reach"] >= ta["reach"]]
        if not beaten:
            return text + (
                f". As the paper says, a greedy ascent reaches the goal from more cells on temporal "
                f"abstraction's map than on any other; it has {maxima}."
            )
        return text + (
            f". Against the paper's reading, a greedy ascent on temporal abstraction's map reaches the goal "
            f"from no more cells than on {' and '.join(beaten)}; it has {maxima}."
        )
    reach = ta["reach"] >= base["reach"]
    if fewer and reach:
        return text + ". Temporal abstraction's map is at least as smooth toward the goal as the baseline's."
    worse = [
        w
        for w, bad in (("more local maxima", not fewer), ("fewer cells whose ascent reaches the goal", not reach))
        if bad
    ]
    return text + (
        f". Temporal abstraction's map is rougher than the baseline's ({' and '.join(worse)}), where the "
        "paper calls the three paths similar."
    )
