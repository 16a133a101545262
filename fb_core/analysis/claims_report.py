"""The claims page as HTML: the budget of a profile against the paper's, the verdict
vocabulary, one table row per claim (claim, the paper's words, verdict colour-coded, the
deciding numbers with interval and n, the budget) and the rules in a folded section.

Every function returns an HTML string built from the verdict objects of
fb_core.analysis.claims (nothing is typed here but the paper's quotations)."""

from __future__ import annotations

import html
import inspect
import math

from fb_core.analysis.stats import ALPHA
from fb_core.experiments.profiles import LADDER
from fb_core.analysis.verdicts import FAILS, HOLDS, INCONCLUSIVE, NOT_TESTABLE, NOT_YET, VACUOUS, VOCABULARY

#: The paper's own words for each claim (quoted from the LaTeX source, shared/paper).
PAPER_WORDS: dict[int, str] = {
    1: "Effective rank decreases by increasing k or gamma in both discrete (top) and continuous (bottom).",
    2: "Discount-driven compression is abrupt and unstable, often causing collapse in stable rank and entropy. "
       "Temporal abstraction instead induces a controlled spectral decay [...] maintaining higher spectral entropy.",
    3: "The constant C_rep > 0 is a worst-case bound [...] In practice, we believe the spectral decay of P~^pi "
       "to be significantly faster than suggested by the worst-case bound derived here.",
    4: "Across both discrete and continuous settings, larger k accelerates the decay of tail singular values.",
    5: "Addition of temporal abstraction (k>1) boosts performance, whereas increasing d or gamma alone does not.",
    6: "Empirically, Figure [k ablation] shows performance degrading beyond an optimal k.",
    7: "larger d increases Bellman error, while [...] shows no performance gain without temporal abstraction "
       "(k=1), even when scaling d from 25 to 400.",
    8: "the absolute Bellman error grows with gamma [...] the relative Bellman error decreases, while the episodic "
       "return simultaneously deteriorates.",
    9: "Increasing k (c) does not increase the Bellman error. [...] increasing the degree of temporal abstraction "
       "consistently reduces [the relative Bellman error].",
    10: "Performance is highest in the magenta region around k in [5,10] across moderate gamma and d.",
    11: "A higher return (larger radius) for a similar task horizon can be achieved by combining a lower nominal "
        "gamma with a higher k.",
    12: "similar results hold with learned CNN encoders",
    13: "increasing action repetition did not significantly influence the exploration coverage of the state space",
}

COLOURS = {HOLDS: "#1a7f37", FAILS: "#cf222e", INCONCLUSIVE: "#9a6700", NOT_TESTABLE: "#6e7781", VACUOUS: "#8250df",
           NOT_YET: "#6e7781"}
_STYLE = ("<style>.fbc{border-collapse:collapse;font-size:0.85em;width:100%}.fbc td,.fbc th{border:1px solid #d0d7de;"
          "padding:4px 6px;vertical-align:top;text-align:left}.fbc th{background:#f6f8fa}"
          ".fbv{color:#fff;border-radius:4px;padding:1px 6px;white-space:nowrap;font-weight:600}"
          ".fbc ul{margin:0;padding-left:1.1em}</style>")


def _e(x) -> str:
    return html.escape(str(x))


def badge(verdict: str, reason: str | None = None) -> str:
    col = COLOURS.get(verdict, "#6e7781")
    r = f"<br><small>{_e(reason)}</small>" if reason else ""
    return f'<span class="fbv" style="background:{col}">{_e(verdict)}</span>{r}'


def _num(x, fmt=".3g") -> str:
    return "-" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, fmt)


def _parts_cell(c: dict) -> str:
    parts = c.get("parts")
    if not isinstance(parts, list) or not parts:
        return f"<small>{_e(c['evidence'])}</small>"
    items = []
    for p in parts:
        s = p["statistic"]
        scale = "log " if p.get("log_scale") else ""
        ci = (f"{scale}diff {_num(s['diff'])} [{_num(s['lower'])}, {_num(s['upper'])}]"
              if s["lower"] is not None and math.isfinite(s["lower"]) else "no interval")
        items.append(f"<li>{_e(p['part'])} {_e(p['what'])}: {_e(p['a'])} {_num(s['mean_a'])} (n={s['n_a']}) vs "
                     f"{_e(p['b'])} {_num(s['mean_b'])} (n={s['n_b']}); {ci}: <b>{_e(p['outcome'])}</b></li>")
    return "<ul>" + "".join(items) + "</ul>"


def _budget_cell(c: dict) -> str:
    b = c.get("budget")
    if not b:
        return "exact (no training, no seeds)"
    if not b["updates"]:
        return "-"
    upd = "/".join(f"{u:.3g}" for u in b["updates"])
    steps = ", ".join(f"k={k}: {v:.2g}" for k, v in b["base_env_steps"].items())
    seeds = sorted(set(b["seeds"].values()))
    return (f"{upd} updates (paper {b['paper_updates']:.0e}); seeds per group {'/'.join(map(str, seeds))}"
            + (f"; base env steps {steps}" if steps else ""))


def claims_table_html(verdicts: list, claims_text: dict) -> str:
    """One row per claim: number, claim (as the book states it), the paper's words, verdict,
    deciding numbers (each part: means, n, the difference and its interval, the outcome), budget."""
    rows = []
    for c in verdicts:
        n = c["claim"]
        rows.append(f"<tr><td>{n}</td><td>{_e(claims_text.get(n, ''))}</td><td><i>{_e(PAPER_WORDS.get(n, ''))}</i></td>"
                    f"<td>{badge(c['verdict'], c.get('reason'))}</td><td>{_parts_cell(c)}</td>"
                    f"<td><small>{_e(_budget_cell(c))}</small></td></tr>")
    head = ("<tr><th>#</th><th>claim</th><th>the paper's words</th><th>verdict</th>"
            f"<th>deciding numbers (mean, n; difference and its {100 * (1 - 2 * ALPHA):.0f} % interval)</th>"
            "<th>budget</th></tr>")
    return _STYLE + f'<table class="fbc">{head}{"".join(rows)}</table>'


def budget_html(profile) -> str:
    """The profile's budget against the paper's: updates per run, seeds, runs (computed)."""
    from fb_core.analysis.claims import paper_updates
    from fb_core.experiments.figures import profile_runs
    from fb_core.experiments.profiles import FULL, get_profile

    prof = get_profile(profile)

    def summary(p):
        runs = profile_runs(p)
        steps = sorted({r.config["steps"] for r in runs})
        seeds = sorted({len(s.seeds) for s in p.studies if s.points})
        return len(runs), steps, seeds, sum(r.config["steps"] for r in runs)

    n, steps, seeds, total = summary(prof)
    fn, fsteps, fseeds, ftotal = summary(FULL)
    row = lambda name, n, st, se, tot: (f"<tr><td>{name}</td><td>{n}</td><td>{'/'.join(f'{s:.3g}' for s in st)}</td>"  # noqa: E731
                                        f"<td>{'/'.join(map(str, se))}</td><td>{tot:.2g}</td></tr>")
    return (_STYLE + '<table class="fbc"><tr><th>profile</th><th>runs</th><th>gradient updates per run</th>'
            "<th>seeds per point</th><th>updates in all</th></tr>"
            + row(f"{prof.name} (this book)", n, steps, seeds, total) + row("full (the paper)", fn, fsteps, fseeds, ftotal)
            + f"</table><p><small>The paper trains {paper_updates():.0e} updates per run; this profile's budget: "
              f"{_e(prof.budget)}.</small></p>")


def vocabulary_html() -> str:
    items = "".join(f"<li>{badge(v)} {_e(text)}</li>" for v, text in VOCABULARY.items())
    return f"<ul style='list-style:none;padding-left:0'>{items}</ul>"


def rules_html() -> str:
    """Each claim's rule (its function's docstring) and the shared definitions, folded."""
    from fb_core.analysis import claims, claims_discrete, stats, verdicts

    fns = {1: claims_discrete.claim1, 2: claims_discrete.claim2, 3: claims_discrete.claim3, **claims.CLAIM_FUNCTIONS}
    body = "".join(f"<p><b>Claim {n}.</b> {_e(inspect.getdoc(f))}</p>" for n, f in fns.items())
    common = "".join(f"<pre style='white-space:pre-wrap;font-size:0.85em'>{_e(inspect.getdoc(m))}</pre>"
                     for m in (claims, verdicts))
    why = _e(stats.WHY_WELCH)
    return (f"<details><summary><b>The rules, written before the numbers (click to open)</b></summary>{body}"
            f"<p><b>Why Welch's t for 2-5 seeds.</b> {why}</p>{common}</details>")


def complete_profiles(store=None, names=LADDER) -> list[str]:
    """The profiles (of `names`, in ladder order) whose every run is complete in the store."""
    from fb_core.analysis.tables import missing_runs

    return [n for n in names if not missing_runs(store, n)]


def _short(c: dict) -> str:
    """The deciding numbers of a verdict in one cell: each part's difference and interval."""
    parts = c.get("parts")
    if not isinstance(parts, list) or not parts:
        return ""
    bits = []
    for p in parts:
        s = p["statistic"]
        if s["lower"] is not None and math.isfinite(s["lower"]):
            scale = "log " if p.get("log_scale") else ""
            bits.append(f"{_e(p['part'])} {scale}{_num(s['diff'])} [{_num(s['lower'])}, {_num(s['upper'])}] "
                        f"n={s['n_a']}/{s['n_b']}")
    return "<br>".join(bits)


def ladder_verdicts(store=None, profiles=None) -> dict:
    """{profile: [verdict objects of claims 1-13]} for every complete profile of the ladder
    (or the given ones)."""
    from fb_core.analysis.claims import all_claims

    names = complete_profiles(store) if profiles is None else list(profiles)
    return {n: all_claims(store, n) for n in names}


def ladder_html(by_profile: dict, claims_text: dict) -> str:
    """One row per claim, one column per profile (ladder order): the verdict, colour-coded,
    with each part's difference, interval and seeds, and the updates per run in the header,
    so that a reader sees which claims hold at every budget, which appear only with longer
    training and which vanish."""
    from fb_core.experiments.figures import profile_runs

    names = [n for n in LADDER if n in by_profile] + [n for n in by_profile if n not in LADDER]
    if not names:
        return "<p>No profile's runs are complete in this store.</p>"
    head = "".join(
        f"<th>{_e(n)}<br><small>{' / '.join(f'{int(s):,}' for s in sorted({r.config['steps'] for r in profile_runs(n)}))}"
        f" updates per run</small></th>" for n in names)
    rows = []
    claims = [c["claim"] for c in by_profile[names[0]]]
    for i, k in enumerate(claims):
        cells = "".join(f"<td>{badge(by_profile[n][i]['verdict'], by_profile[n][i].get('reason'))}"
                        f"<br><small>{_short(by_profile[n][i])}</small></td>" for n in names)
        rows.append(f"<tr><td>{k}</td><td>{_e(claims_text.get(k, ''))}</td>{cells}</tr>")
    return _STYLE + f'<table class="fbc"><tr><th>#</th><th>claim</th>{head}</tr>{"".join(rows)}</table>'
