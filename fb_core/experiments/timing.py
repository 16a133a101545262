"""Where a sweep's time went, from the run store alone: the trainer writes the seconds of every
evaluation interval (collection, update, evaluation, checkpoint) into each summary
(``timing_by_interval``), the same list for every member of a population. This groups the
runs of a profile into their populations and reports, per population, the milliseconds per
agent-update of each interval, so a run that slows down as training goes on shows as a ratio
last / first above 1 (the question of issue 11: "slowing as training went on, find out why").
"""

from __future__ import annotations

from typing import Callable

from fb_core.experiments.figures import profile_runs
from fb_core.experiments.store import RunStore


def population_timings(summaries: list[dict]) -> list[dict]:
    """Summaries -> one row per population (members share their `timing_by_interval`):
    G, kmax, k values, env, the gradient steps of each interval and ms per agent-update of the
    update alone and of update + collection per interval; `update_ratio_last_first` compares
    the last interval with the first (warm-up collection is in the first interval's collect,
    so the update time is the fairer comparison). Summaries without interval timings (trained
    before the trainer wrote them) are skipped."""
    pops: dict[tuple, dict] = {}
    for s in summaries:
        iv = s.get("timing_by_interval")
        if not iv:
            continue
        key = (s.get("env"), s.get("population_size"), tuple(tuple(sorted(x.items())) for x in iv))
        p = pops.setdefault(
            key,
            {
                "env": s.get("env"),
                "G": int(s.get("population_size") or 0),
                "ks": [],
                "intervals": iv,
                "wall_s": s.get("wall_s"),
            },
        )
        p["ks"].append(int(s["k"]))
    rows = []
    for p in pops.values():
        G, prev, per_update, per_step, steps = p["G"], 0, [], [], []
        for x in p["intervals"]:
            n = int(x["step"]) - prev
            prev = int(x["step"])
            if n <= 0 or G <= 0:
                continue
            steps.append(n)
            per_update.append(1e3 * float(x["update_s"]) / (G * n))
            per_step.append(1e3 * (float(x["update_s"]) + float(x["collect_s"])) / (G * n))
        if not per_update:
            continue
        rows.append(
            {
                "env": p["env"],
                "G": G,
                "members": len(p["ks"]),
                "ks": sorted(p["ks"]),
                "kmax": max(p["ks"]),
                "interval_steps": steps,
                "update_ms_per_agent_update": per_update,
                "train_ms_per_agent_update": per_step,
                "update_ratio_last_first": per_update[-1] / per_update[0] if per_update[0] > 0 else None,
                "wall_s": p["wall_s"],
            }
        )
    rows.sort(key=lambda r: (r["env"], r["kmax"], r["G"]))
    return rows


def store_timings(profile, store=None) -> list[dict]:
    """`population_timings` of the complete runs of `profile` in `store`."""
    store = RunStore.of(store)
    backend = store.backend
    summaries = [store.summary(r.run_id) for r in profile_runs(profile, None, backend) if store.is_complete(r.run_id)]
    return population_timings(summaries)


def format_timings(rows: list[dict], log: Callable = print) -> None:
    for r in rows:
        upd = " ".join(f"{x:.1f}" for x in r["update_ms_per_agent_update"])
        ratio = r["update_ratio_last_first"]
        log(
            f"{r['env']:10s} G={r['G']:2d} k={','.join(map(str, sorted(set(r['ks']))))} (kmax {r['kmax']}): "
            f"update ms per agent-update by interval {upd}; last / first {ratio:.2f}"
        )
