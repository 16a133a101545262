"""The "Paper / Here" result under every figure: the paper's sentence for each claim the figure
carries, then what this profile's data show, the verdict and the numbers that decided it (each
part in the rules' own words, fb_core.analysis.verdicts.part_text, as the CLI and the claims
page write it).

Everything is read from the verdict objects (fb_core.analysis.schema.Verdict) of
fb_core.analysis.claims (``continuous_claims``, ``all_claims``) and
fb_core.analysis.claims_discrete, the same objects the claims page shows. A discrete claim
(exact computations) has no parts and no budget: its evidence is shown.
Nothing here is typed but the words around the numbers. This module returns data and text;
the HTML block is fb_core.booktools.claims_html.paper_here_html.
"""

from __future__ import annotations

from fb_core.analysis.claims_report import PAPER_WORDS
from fb_core.analysis.schema import Budget, Verdict, updates_text
from fb_core.analysis.verdicts import NOT_YET, part_text


def paper_seeds() -> int:
    """Seeds per point of the paper (the full profile's studies)."""
    from fb_core.experiments.profiles import FULL

    return max(len(s.seeds) for s in FULL.studies if s.points)


def _updates(n) -> str:
    return updates_text(n, short=True)


def budget_text(budget: Budget | None, seeds_paper: int) -> str:
    """'3,000 updates per run, 2-3 seeds; the paper: 1e6 updates, 5 seeds' from a verdict's
    budget; 'exact computation (no training, no seeds)' without one."""
    if budget is None or not budget.updates:
        return "exact computation, no training and no seeds" if budget is None else "no runs judged"
    upd = "/".join(_updates(u) for u in budget.updates)
    ns = sorted(set(budget.seeds.values()))
    seeds = (f"{ns[0]}" if len(ns) == 1 else f"{ns[0]}-{ns[-1]}") if ns else "?"
    return (
        f"{upd} updates per run, {seeds} seed{'s' if ns != [1] else ''}; the paper: "
        f"{_updates(budget.paper_updates)} updates, {seeds_paper} seeds"
    )


def paper_here(verdicts: list[Verdict], seeds_paper: int | None = None) -> list[dict]:
    """One entry per verdict: {claim, paper, budget, verdict, reason, numbers, deciding, note},
    where `paper` is the paper's sentence, `budget` the 'Here (...)' text, `numbers` the
    deciding comparisons as text (one per part), `deciding` the one the scorecard shows
    (scorecard.deciding_part) and `note` the evidence where there are no parts (a discrete
    claim, a claim not testable on this profile), or what is missing."""
    from fb_core.analysis.scorecard import deciding_part

    seeds_paper = paper_seeds() if seeds_paper is None else seeds_paper
    out = []
    for v in verdicts:
        parts = v.parts
        if v.verdict == NOT_YET:  # its evidence names the store's folder: not for a page
            note, btext = "the run store lacks runs of this claim; `python cli.py sweep` trains them", "no runs judged"
        else:
            note = "" if parts else v.evidence
            btext = budget_text(v.budget, seeds_paper)
        top = deciding_part(v) if parts else None
        out.append(
            {
                "claim": v.claim,
                "paper": PAPER_WORDS.get(v.claim, ""),
                "budget": btext,
                "verdict": v.verdict,
                "reason": v.reason,
                "numbers": [part_text(p) for p in parts],
                "deciding": part_text(top) if top else "",
                "note": note,
            }
        )
    return out


def paper_here_text(entry: dict) -> str:
    """An entry of ``paper_here`` as plain text: 'Paper: ... Here (...): verdict (reason); numbers'."""
    verdict = entry["verdict"] + (f" ({entry['reason']})" if entry["reason"] else "")
    tail = "; ".join(entry["numbers"]) or entry["note"]
    return f"Paper (claim {entry['claim']}): \u201c{entry['paper']}\u201d Here ({entry['budget']}): {verdict}" + (
        f". {tail}" if tail else "."
    )


def figure_verdicts(label: str, profile, store=None) -> list[Verdict]:
    """The verdicts of the claims a figure carries (``FIGURES[label].claims``), from the run
    store (None: the default one), as the claims page computes them."""
    from fb_core.analysis.claims import continuous_claims
    from fb_core.experiments.figures import FIGURES, figure_label

    claims = FIGURES[figure_label(label)].claims
    return continuous_claims(store, profile, claims=claims) if claims else []
