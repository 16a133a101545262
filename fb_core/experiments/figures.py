"""Which runs each figure needs, as a function of the profile, and their deduplicated union.

A figure declaration is a ``Figure``: the paper's label, the claims it supports, and a
function ``points(profile) -> [(study, overrides, seed), ...]``. Most figures read whole
studies of the profile (``from_studies``); fig:cover_full names its four panels' settings.
``profile_runs`` resolves every point to the trainer's full configuration, gives it its run
id (a hash of that configuration) and merges duplicates: a run several figures use appears
once, with every figure and study that uses it.
"""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass
from typing import Callable, Iterable, Mapping, Sequence

from fb_core.errors import UsageError
from fb_core.experiments.backend import DEFAULT_BACKEND, Backend, deep_merge, run_id
from fb_core.experiments.profiles import Profile, get_profile


@dataclass(frozen=True)
class Figure:
    label: str  # the paper's \label
    title: str  # what it shows
    claims: tuple  # claims (1-13) it supports
    points: Callable  # profile -> list of (study name, config overrides, seed)
    #: files of each of its runs, beyond config, summary and metrics, that the figure's page
    #: loads: the trainer's model.pt and replay.pt, or spectrum.json (the singular values the
    #: spectral page computes from model and replay, fb_core.analysis.models.run_spectrum);
    #: results bundles pack only these
    artifacts: tuple = ()


@dataclass(frozen=True)
class RunRequest:
    """One run of a profile, resolved: what to train and who needs it."""

    run_id: str  # hash of the resolved configuration
    config: Mapping  # the resolved configuration (config_to_dict of the trainer's config)
    studies: tuple  # studies of the profile that contain it
    figures: tuple  # figure labels that need it
    claims: tuple  # claims served (union over its studies)
    artifacts: tuple = ()  # files beyond config, summary and metrics that its figures load


def from_studies(*names: str) -> Callable:
    def points(profile: Profile) -> list:
        return [
            (name, dict(p), seed)
            for name in names
            for p in profile.study(name).points
            for seed in profile.study(name).seeds
        ]

    points.__doc__ = f"every point and seed of the studies {', '.join(names)}"
    return points


def _other_map_points(profile: Profile) -> list:
    """The k study's points on the maps other than the default one, every seed: the runs claim 13
    reads at equal updates, as the paper measures coverage (issue 38)."""
    env = profile.figure_defaults["env"]
    st = profile.study("k")
    return [("k", dict(p), seed) for p in st.points if p.get("env", env) != env for seed in st.seeds]


def _cover_points(profile: Profile) -> list:
    """The four columns of the continuous half of fig:cover_full, first seed of study k."""
    fd = profile.figure_defaults
    seed = profile.study("k").seeds[0]
    base = dict(k=1, gamma=fd["gamma"], d=fd["d"])
    return [
        ("k", base, seed),  # Baseline
        ("k_x_d", {**base, "d": fd["low_rank_d"]}, seed),  # Low-Rank
        ("k_x_gamma", {**base, "gamma": fd["high_gamma"]}, seed),  # High gamma
        ("k", {**base, "k": fd["k"]}, seed),  # Temporal abstraction
    ]


COVER_COLUMNS = ("Baseline", "Low-Rank", "High gamma", "Temp. Abs.")

#: The paper's figure and table numbers, in the order of its LaTeX source (figures 1-9 in the
#: main text and the appendix's first sections, 10-12 after them; one table). The book's page
#: titles use them ("Fig. 4: ..."), with the label in small type.
PAPER_NUMBERS = {
    "fig:cover": "Fig. 1",
    "fig:spectral_analysis": "Fig. 2",
    "fig:environments": "Fig. 3",
    "fig:abtations_k_vs_z_vs_gamma": "Fig. 4",
    "fig:bellman_ablations": "Fig. 5",
    "fig:ablations_extra": "Fig. 6",
    "fig:k_z_gamma_heatmap": "Fig. 7",
    "fig:supplement-parallel_plot": "Fig. 8",
    "fig:supplement-training": "Fig. 9",
    "fig:cover_full": "Fig. 10",
    "fig:normalized_bellman_ablations": "Fig. 11",
    "fig:coverage": "Fig. 12",
    "tab:hyperparameters": "Table 1",
}

FIGURES: dict[str, Figure] = {
    f.label: f
    for f in (
        # the cover figure carries none of the claims: its reading (the Q landscape) is checked on
        # its own page (fb_core.analysis.landscape)
        Figure(
            "fig:cover_full",
            "SR slice and Q of trained FB models: baseline, low rank, high gamma, temporal abstraction",
            (),
            _cover_points,
            artifacts=("model.pt",),
        ),
        Figure(
            "fig:spectral_analysis",
            "effective rank of F B^T for several k and gamma (continuous row)",
            (4, 15),
            from_studies("k", "k_x_gamma"),
            artifacts=("spectrum.json",),
        ),
        Figure(
            "fig:abtations_k_vs_z_vs_gamma",
            "episodic return vs k; vs k and d; vs k and gamma",
            (5, 6, 7, 8),
            from_studies("k", "k_x_d", "k_x_gamma"),
        ),
        Figure(
            "fig:bellman_ablations",
            "absolute Bellman error vs d (k = 1), vs gamma (k = 1), vs k",
            (7, 8, 9),
            from_studies("k", "k_x_d", "k_x_gamma"),
        ),
        Figure(
            "fig:normalized_bellman_ablations",
            "normalised Bellman error vs d, gamma, k",
            (7, 8, 9, 14, 16),
            from_studies("k", "k_x_d", "k_x_gamma"),
        ),
        Figure(
            "fig:ablations_extra",
            "return for image and state inputs; return vs effective horizon",
            (11, 12),
            from_studies("k", "pixels", "k_x_gamma"),
        ),
        Figure(
            "fig:k_z_gamma_heatmap",
            "return heatmaps k x d and k x gamma",
            (10,),
            from_studies("k", "k_x_d", "k_x_gamma"),
        ),
        Figure(
            "fig:supplement-parallel_plot",
            "parallel coordinates k, gamma, d -> return",
            (5, 8),
            from_studies("k", "k_x_d", "k_x_gamma"),
        ),
        Figure(
            "fig:supplement-training",
            "training curves of return varying d, gamma, k",
            (5, 6, 7, 8),
            from_studies("k", "k_x_d", "k_x_gamma"),
        ),
        Figure(
            "fig:coverage",
            "states visited during training on Large-Maze for each k",
            (13,),
            from_studies("coverage"),
            artifacts=("replay.pt",),
        ),
        # not a paper figure: claim 13 at equal updates (the paper's "one interaction in the k-repeat environment per
        # training step"), on the k study's runs of the maps other than the default (long-10, long-11)
        Figure(
            "fig:coverage_updates",
            "coverage at equal updates on the other maps (claim 13 as the paper measures it; ours, not a paper figure)",
            (13,),
            _other_map_points,
        ),
        # not a paper figure: the runs of claim 6's learning-rate sensitivity (the long rung's
        # lr_ratio study), read under claim 6 on the claims page, carrying no claim's verdict
        Figure(
            "fig:lr_ratio",
            "return of k = 10 and k = 50 with B and the actor at a tenth of F's learning rate "
            "(claim 6's sensitivity; ours, not the paper's)",
            (),
            from_studies("lr_ratio"),
        ),
    )
}


def figure_label(name: str) -> str:
    """'coverage' or 'fig:coverage' -> 'fig:coverage'; UsageError on an unknown name."""
    label = name if name.startswith("fig:") else f"fig:{name}"
    if label not in FIGURES:
        raise UsageError(f"invalid figure {name!r}: choose from {', '.join(map(repr, FIGURES))}")
    return label


def resolve(profile: Profile, overrides: Mapping, seed: int, backend: Backend = DEFAULT_BACKEND) -> dict:
    """The trainer's full configuration of one point of a profile."""
    values = deep_merge(deep_merge(dict(profile.overrides), dict(overrides)), {"seed": seed})
    return backend.make(profile.train_profile, values)


def profile_runs(profile, only: Sequence[str] | None = None, backend: Backend = DEFAULT_BACKEND) -> list[RunRequest]:
    """Every run the figures of a profile need (or only those of the figures `only`),
    deduplicated by run id, in a stable order (first appearance)."""
    profile = get_profile(profile)
    labels = [figure_label(n) for n in only] if only else list(FIGURES)
    key = (id(profile), tuple(labels), tuple(id(FIGURES[label]) for label in labels), backend)
    hit = _PROFILE_RUNS.get(key)
    if hit is None or hit[0] is not profile:  # the profile is held by the entry: its id is not reused
        hit = _PROFILE_RUNS[key] = (profile, _profile_runs(profile, labels, backend))
    return [dataclasses.replace(r, config=_copy(r.config)) for r in hit[1]]  # the caller's own dicts


#: profile_runs' results by (profile, figures, backend): a book page asks for the same lists
#: dozens of times, and resolving the full profile's points costs seconds each time.
_PROFILE_RUNS: dict[tuple, tuple] = {}


def _copy(config: Mapping) -> dict:
    """A config dict the caller may change: its nested values copied (the trainer's are flat)."""
    return {k: copy.deepcopy(v) if isinstance(v, (dict, list)) else v for k, v in config.items()}


def _profile_runs(profile: Profile, labels: list[str], backend: Backend) -> list[RunRequest]:
    merged: dict[str, dict] = {}
    for label in labels:
        for study, overrides, seed in FIGURES[label].points(profile):
            cfg = resolve(profile, overrides, seed, backend)
            rid = run_id(cfg)
            entry = merged.setdefault(rid, {"config": cfg, "studies": [], "figures": [], "claims": [], "artifacts": []})
            for key, value in (("studies", study), ("figures", label)):
                if value not in entry[key]:
                    entry[key].append(value)
            entry["artifacts"] += [a for a in FIGURES[label].artifacts if a not in entry["artifacts"]]
            for c in profile.study(study).claims:
                if c not in entry["claims"]:
                    entry["claims"].append(c)
    return [
        RunRequest(
            rid,
            e["config"],
            tuple(e["studies"]),
            tuple(e["figures"]),
            tuple(sorted(e["claims"])),
            tuple(sorted(e["artifacts"])),
        )
        for rid, e in merged.items()
    ]


def width_check(runs: Iterable[RunRequest]) -> dict:
    """Whether every run's embedding d is at most its networks' width: F's and B's output layers
    are Linear(hidden, d), so rank(F B^T) <= min(d, hidden) and a d above the width cannot use
    its extra dimensions. {'above': [(run_id, d, hidden)...], 'largest': (d, hidden) of the
    largest d / hidden among the runs}."""
    runs = list(runs)
    above = [
        (r.run_id, int(r.config["d"]), int(r.config["hidden"]))
        for r in runs
        if int(r.config["d"]) > int(r.config["hidden"])
    ]
    largest = max(
        ((int(r.config["d"]), int(r.config["hidden"])) for r in runs), key=lambda dh: dh[0] / dh[1], default=None
    )
    return {"above": above, "largest": largest}


def width_line(w: dict) -> str:
    """`width_check`'s result in one line, for `status`."""
    if w["largest"] is None:
        return "no runs"
    if not w["above"]:
        return (
            f"every run's d is within its networks' width (rank(F B^T) <= min(d, hidden)); the largest d / width "
            f"is {w['largest'][0]}/{w['largest'][1]}"
        )
    shown = ", ".join(f"{rid} (d {d} > width {h})" for rid, d, h in w["above"][:5])
    return (
        f"{len(w['above'])} run(s) with d above their networks' width, which cannot use their extra dimensions "
        f"(rank(F B^T) <= min(d, hidden)): {shown}" + (", ..." if len(w["above"]) > 5 else "")
    )


def figure_runs(label: str, profile, backend: Backend = DEFAULT_BACKEND) -> list[RunRequest]:
    return profile_runs(profile, [label], backend)


def estimate_cost(runs: Iterable[RunRequest], agent_updates_per_s: float) -> dict:
    """Agent-updates and seconds of training at an assumed throughput."""
    updates = sum(int(r.config["steps"]) for r in runs)
    return {"agent_updates": updates, "seconds": updates / agent_updates_per_s}
