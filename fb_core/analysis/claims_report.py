"""The claims page's data: the verdicts of every complete rung of the ladder and of each
committed slice of a rung in training (judged alone and together), the operating
characteristic's inputs, and small readings of verdict objects (the deciding parts, the
strongest rung). Data only: fb_core.booktools.claims_html renders them."""

from __future__ import annotations

from fb_core.analysis.registry import REGISTRY
from fb_core.experiments.profiles import LADDER
from fb_core.experiments.store import RunStore

#: The paper's own words for each claim (defined once, in fb_core.analysis.registry).
PAPER_WORDS: dict[int, str] = {n: c.paper for n, c in REGISTRY.items()}


def rung_names(by_profile: dict) -> list:
    return [n for n in LADDER if n in by_profile] + [n for n in by_profile if n not in LADDER]


def strongest(by_profile: dict) -> str:
    """The rung with the most updates per run (the last of the ladder present)."""
    return rung_names(by_profile)[-1]


def _rungs_in_training(store=None):
    """(store, [(profile, its slice names, the names whose runs are all complete)]) for every
    sliced rung of the ladder that is not complete in the store (run ids of the store's
    backend)."""
    from fb_core.experiments.profiles import get_profile
    from fb_core.experiments.slices import slice_names, slice_runs

    store = RunStore.of(store)
    sliced = [rung for rung in LADDER if get_profile(rung).slices]
    done = set(complete_profiles(store, sliced))
    out = []
    for rung in sliced:
        prof = get_profile(rung)
        if rung not in done:
            names = slice_names(prof)
            out.append(
                (
                    prof,
                    names,
                    [n for n in names if all(store.is_complete(r.run_id) for r in slice_runs(prof, n, store.backend))],
                )
            )
    return store, out


def slice_readings(store=None) -> dict:
    """{slice name: verdicts of claims 4-16 on that slice's runs alone (claims.slice_claims)}
    for every complete slice of a sliced rung still in training (``claims --slice``'s reading)."""
    from fb_core.analysis.claims import slice_claims

    store, rungs = _rungs_in_training(store)
    return {name: slice_claims(store, prof, name) for prof, _, have in rungs for name in have}


def rung_so_far(store=None) -> dict:
    """{"RUNG (k of n slices)": verdicts of claims 4-16 on the runs of every slice of that
    rung complete in the store, judged together (claims.slices_claims)} for every sliced rung of
    the ladder still in training with at least one complete slice: the partial reading the
    scorecard and the forest plots show beside the complete rungs."""
    from fb_core.analysis.claims import slices_claims

    store, rungs = _rungs_in_training(store)
    return {
        f"{prof.name} ({len(have)} of {len(names)} slices)": slices_claims(store, prof, have)
        for prof, names, have in rungs
        if have
    }


def rung_so_far_rows(store=None) -> list[dict]:
    """The run rows (tables.runs_table) behind `rung_so_far`: the runs of every complete slice
    of each rung in training, for the provenance footer of a page that shows its reading."""
    from fb_core.analysis.tables import runs_table
    from fb_core.experiments.slices import slice_runs

    store, rungs = _rungs_in_training(store)
    out = []
    for prof, _, have in rungs:
        ids = {r.run_id for name in have for r in slice_runs(prof, name, store.backend)}
        out += [row for row in runs_table(store, prof.name) if row["run_id"] in ids]
    return out


def oc_inputs(store=None, profiles=None) -> dict:
    """{rung: decision table} of the complete rungs (ladder order): what the operating
    characteristic reads its layouts from (fb_core.analysis.operating)."""
    from fb_core.analysis.claims import results_rows

    names = complete_profiles(store) if profiles is None else [n for n in LADDER if n in profiles]
    return {n: results_rows(store, n) for n in names}


def complete_profiles(store=None, names=LADDER) -> list[str]:
    """The profiles (of `names`, in ladder order) whose every run is complete in the store."""
    from fb_core.analysis.tables import missing_runs

    store = RunStore.of(store)
    return [n for n in names if not missing_runs(store, n)]


def judged_profiles(store=None) -> list[str]:
    """The rungs (ladder order) whose runs the rules read: every complete rung, and every sliced
    rung still in training with at least one complete slice (its committed slices' runs, what the
    scorecard reads it on so far). What the rules page's budgets, operating characteristic and
    seed pairing read, so that a rung does not vanish from them while a new slice trains."""
    store, rungs = _rungs_in_training(store)
    partial = {prof.name for prof, _, have in rungs if have}
    done = set(complete_profiles(store))
    return [n for n in LADDER if n in done or n in partial]


def ladder_verdicts(store=None, profiles=None) -> dict:
    """{profile: [verdict objects of claims 1-13]} for every complete profile of the ladder
    (or the given ones)."""
    from fb_core.analysis.claims import all_claims

    names = complete_profiles(store) if profiles is None else list(profiles)
    return {n: all_claims(store, n) for n in names}
