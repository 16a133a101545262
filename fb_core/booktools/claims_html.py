"""The claims' HTML: verdict badges, the scorecard, each claim's section of the claims page
(heading, deciding numbers rung by rung), the budget table, the vocabulary, the thresholds,
the rules (their docstrings rendered), and the "Paper / Here" block under a figure.

The data come from fb_core.analysis (claims_report, scorecard, paper_here: verdict objects and
rows, no HTML there); this module only renders them."""

from __future__ import annotations

import html
import inspect

from fb_core.analysis.claims_report import PAPER_WORDS, rung_names, strongest  # noqa: F401
from fb_core.analysis.decide import OVERLAP, WHY_T
from fb_core.analysis.schema import updates_text
from fb_core.analysis.verdicts import (
    FAILS,
    HOLDS,
    INCONCLUSIVE,
    NOT_TESTABLE,
    NOT_YET,
    VACUOUS,
    VOCABULARY,
    RULES_VERSION,
    part_text,
    rules_hash,
)
from fb_core.experiments.profiles import LADDER


COLOURS = {
    HOLDS: "#1a7f37",
    FAILS: "#cf222e",
    INCONCLUSIVE: "#9a6700",
    NOT_TESTABLE: "#6e7781",
    VACUOUS: "#8250df",
    NOT_YET: "#6e7781",
}
_STYLE = (
    "<style>.fbc{border-collapse:collapse;font-size:0.85em;width:100%;table-layout:auto}"
    ".fbc td,.fbc th{border:1px solid #d0d7de;padding:4px 6px;vertical-align:top;text-align:left}"
    ".fbc th{background:#f6f8fa}.fbv{color:#fff;border-radius:4px;padding:1px 6px;white-space:nowrap;"
    "font-weight:600}.fbc ul{margin:0;padding-left:1.1em}.fbc small{color:#444}</style>"
)


def _e(x) -> str:
    return html.escape(str(x))


def badge(verdict: str, reason: str | None = None, budget: str | None = None) -> str:
    """A verdict's coloured badge, its reason and (when given) its budget under it."""
    col = COLOURS.get(verdict, "#6e7781")
    r = f"<br><small>{_e(reason)}</small>" if reason else ""
    b = f"<br><small>{_e(budget)}</small>" if budget else ""
    return f'<span class="fbv" style="background:{col}">{_e(verdict)}</span>{r}{b}'


_CARD = (
    "<style>.fbsc{border-collapse:collapse;font-size:0.8em;width:100%}.fbsc td,.fbsc th{border-top:1px solid "
    "#d0d7de;padding:3px 4px;vertical-align:top;text-align:left}.fbsc th{background:#f6f8fa;font-size:0.95em}"
    ".fbsc .fbv{white-space:normal;display:inline-block;line-height:1.25}.fbsc .why td{border-top:none;"
    "color:#333;font-size:0.92em;padding-top:0;padding-bottom:6px}.fbsc small{color:#333;font-size:0.9em}"
    # <small> in em: the theme's is in rem, larger than a phone's table text
    ".fbscw{overflow-x:auto;max-width:100%}"
    ".fbsc .stmt-short{display:none}"
    # a phone: the statement shortened (not hidden), the cells wrap so that the table fits the column
    "@media (max-width:600px){.fbsc .stmt{display:none}.fbsc .stmt-short{display:inline}.fbsc{font-size:0.74em}"
    # fixed columns of a quarter each: the cells wrap inside them and the table keeps to the column
    ".fbsc{table-layout:fixed !important;width:100% !important}.fbsc td,.fbsc th{padding:2px 3px}"
    ".fbsc td,.fbsc th{overflow-wrap:anywhere}"
    # a verdict's word is never cut ("inconclusiv|e"): the pill a little smaller, the claim's column narrower
    ".fbsc .fbv{font-size:0.85em;padding:1px 2px;overflow-wrap:normal;word-break:keep-all}"
    ".fbsc tr:first-child th:first-child{width:22%}}</style>"
)

SHORT_STATEMENT = 40  # characters of a claim's statement kept on a phone (the whole one in its tooltip and section)


def short_statement(text: str, width: int = SHORT_STATEMENT) -> str:
    """A claim's statement cut at a word boundary to about `width` characters, with an ellipsis."""
    if len(text) <= width:
        return text
    cut = text[:width].rsplit(" ", 1)[0].rstrip(",;:")
    return cut + "…"


def scorecard_html(card: dict) -> str:
    """The scorecard (fb_core.analysis.scorecard) as HTML: a row per claim (linking to its
    section), a column per rung and committed slice, each cell the verdict badge with its
    deciding comparison (named by what it compares; "another comparison" where it is not the
    strongest column's), its effect and interval; under each row its computed line of why in plain
    words. Fits a phone's width: below 600 px the statements are shortened (``short_statement``;
    the claim's number links to its section) and the cells wrap."""
    cols = card["columns"]
    ups = card.get("updates", {})
    head = "".join(
        f"<th>{_e(c)}" + (f"<br><small>{_e(ups[c])} updates</small>" if ups.get(c) else "") + "</th>" for c in cols
    )
    body = []
    for r in card["rows"]:
        cells = []
        for c in cols:
            x = r["cells"].get(c)
            if x is None or x["verdict"] == NOT_TESTABLE:
                cells.append("<td><small>—</small></td>" if x is None else f"<td>{badge(x['verdict'])}</td>")
                continue
            # the effect only: the comparison's name is its tooltip, and a cell deciding on another comparison than
            # the strongest column's says so (the why line under the row names that one)
            other = "" if x.get("same_comparison", True) else " <i>other comparison</i>"
            eff = f"<br><small title='{_e(x['part'])}'>{_e(x['effect'])}{other}</small>" if x.get("effect") else ""
            # "intervals overlap" is what an inconclusive cell's interval shows; other reasons are said
            reason = x.get("reason") or ""
            if (
                x["verdict"] == HOLDS and reason.startswith("on ") and "; " in reason
            ):  # the parts left out, not the list
                reason = reason.split("; ", 1)[1]
            why = f"<br><small>{_e(reason)}</small>" if reason and reason != OVERLAP else ""
            cells.append(f"<td>{badge(x['verdict'])}{why}{eff}</td>")
        body.append(
            f"<tr><td><a href='claims.html#claim-{r['claim']}'><b>{r['claim']}</b></a> "
            f"<span class='stmt'>{_e(r['statement'])}</span>"
            f"<span class='stmt-short' title='{_e(r['statement'])}'>{_e(short_statement(r['statement']))}"
            f"</span></td>{''.join(cells)}</tr>"
            f"<tr class='why'><td colspan='{len(cols) + 1}'>Why: {_e(r['why'])}</td></tr>"
        )
    findings = f"<p class='fb-findings'><b>Findings.</b> {_e(card['findings'])}</p>" if card.get("findings") else ""
    return (
        _STYLE
        + _CARD
        + findings
        + f"<div class='fbscw'><table class='fbsc'><tr><th>claim</th>{head}</tr>{''.join(body)}"
        "</table></div>"
    )


def parts_html(v) -> str:
    """The deciding numbers of one verdict: each part in the rules' own words
    (verdicts.part_text: the groups' means and seeds, the effect and its 95 % interval against
    the threshold, the outcome, and for an undecided part the seeds per group that would give
    an 80 % chance of a decision); the evidence of a claim without parts."""
    if not v.parts:
        return f"<p><small>{_e(v.evidence)}</small></p>"
    out = "<ul>" + "".join(f"<li>{_e(part_text(p))}</li>" for p in v.parts) + "</ul>"
    within = getattr(v, "within_floor", ())
    if within:
        out += (
            f"<p><small>Within the random floor (its k's random actions, 2,000 episodes): "
            f"{_e('; '.join(within))}</small></p>"
        )
    # the claim's other readings (issue 38): each map's own verdict, the excess over random, claim 13's second design
    for name, r in sorted(getattr(v, "readings", {}).items()):
        parts = r.get("parts") or ()
        out += f"<p><small>Reading <i>{_e(name)}</i>: </small>{badge(r['verdict'], r.get('reason'))}</p>" + (
            "<ul>" + "".join(f"<li><small>{_e(part_text(p))}</small></li>" for p in parts) + "</ul>" if parts else ""
        )
    return out


def claim_head_html(n: int, claims_text: dict) -> str:
    """The heading of claim n's section (an anchor the at-a-glance table links to) and the
    paper's words."""
    return (
        f"<h3 id='claim-{n}' style='font-size:1.1em;margin-top:1.1em'>Claim {n}: {_e(claims_text.get(n, ''))}</h3>"
        f"<p><i>The paper: \u201c{_e(PAPER_WORDS.get(n, ''))}\u201d</i></p>"
    )


def verdict_words_html(column: str, sentence: str, trend: str | None = None) -> str:
    """A claim's verdict in plain words (fb_core.analysis.plainwords.verdict_sentence) on the column
    that decides it, and the deciding comparison across the rungs (trend_sentence), if any."""
    more = f"<br><small>Across the rungs, {_e(trend)}</small>" if trend else ""
    return f"<p class='fb-words'><b>{_e(column)}</b>: {_e(sentence)}{more}</p>"


def claim_numbers_html(n: int, by_profile: dict) -> str:
    """Claim n's verdict on every rung and slice (strongest first) with the deciding numbers;
    rungs with the same evidence (the exact discrete claims) are shown once; a slice that cannot
    judge the claim is left out."""
    out, seen = [], {}
    for name in reversed(rung_names(by_profile)):
        v = next((x for x in by_profile[name] if x.claim == n), None)
        if v is None or (name not in LADDER and v.verdict == NOT_TESTABLE):  # a slice that cannot judge it
            continue
        key = (v.verdict, v.reason, v.evidence.split("] ", 1)[-1])
        if key in seen:
            seen[key].append(name)
            continue
        seen[key] = [name]
        out.append((key, v))
    html_ = []
    for key, v in out:
        names = " and ".join(seen[key])
        html_.append(
            f"<p><b>{_e(names)}</b>: {badge(v.verdict, v.reason)} "
            f"<small>{_e(v.budget_text)}</small></p>" + parts_html(v)
        )
    return _STYLE + "".join(html_)


def budget_html(profile, others=()) -> str:
    """Each rung's budget against the paper's: runs, updates per run (and their share of the
    paper's), seeds per point, updates in all, and learning rate x updates for F, B and the
    actor (the step-size budget: the paper's F gets 1e-5 x 1e6 = 10)."""
    from fb_core.analysis.claims import paper_updates
    from fb_core.experiments.figures import profile_runs
    from fb_core.experiments.profiles import FULL, get_profile
    from fb_core.train.config import make_config

    def row(p, label):
        runs = profile_runs(p)
        steps = sorted({r.config["steps"] for r in runs})
        seeds = sorted({len(s.seeds) for s in p.studies if s.points})
        total = sum(r.config["steps"] for r in runs)
        cfg = make_config(p.train_profile)
        main = max(steps, key=lambda s: sum(r.config["steps"] == s for r in runs)) if steps else cfg.steps
        lr = " / ".join(f"{getattr(cfg, f) * main:.3g}" for f in ("lr_f", "lr_b", "lr_actor"))
        share = " / ".join(f"{100 * s / paper_updates():.2g} %" for s in steps)
        return (
            f"<tr><td>{_e(label)}</td><td>{len(runs)}</td><td>{'/'.join(updates_text(s) for s in steps)}<br>"
            f"<small>{share} of the paper's</small></td><td>{'/'.join(map(str, seeds))}</td>"
            f"<td>{total:.2g}</td><td>{lr}</td></tr>"
        )

    prof = get_profile(profile)
    names = [prof.name, *[o for o in others if o != prof.name]]
    body = "".join(row(get_profile(n), n + (" (this book)" if n == prof.name else "")) for n in names)
    from fb_core.booktools.tables_html import stack_on_phone

    table = stack_on_phone(
        "<table class='fbc'><tr><th>rung</th><th>runs</th><th>gradient updates per run</th>"
        "<th>seeds per point</th><th>updates in all</th><th>learning rate x updates (F / B / actor)"
        "</th></tr>" + body + row(FULL, "full (the paper)") + "</table>",
        "fb-stack",
    )
    return (
        _STYLE
        + table
        + f"<p><small>The paper trains {updates_text(paper_updates())} updates per run; this book's profile: "
        f"{_e(prof.budget)}.</small></p>"
    )


def vocabulary_html() -> str:
    items = "".join(f"<li>{badge(v)} {_e(text)}</li>" for v, text in VOCABULARY.items())
    return f"<ul style='list-style:none;padding-left:0'>{items}</ul>"


def thresholds_html() -> str:
    from fb_core.analysis.claims import metric_thresholds

    rows = "".join(
        f"<tr><td>{_e(r['metric'])}</td><td>{_e(r['scale'])}</td><td>{_e(r['threshold'])}</td>"
        f"<td><small>{_e(r['why'])}</small></td></tr>"
        for r in metric_thresholds()
    )
    from fb_core.booktools.tables_html import stack_on_phone

    return _STYLE + stack_on_phone(
        "<table class='fbc'><tr><th>metric</th><th>compared as</th><th>smallest effect of "
        f"interest</th><th>why</th></tr>{rows}</table>",
        "fb-stack",
    )


def rst_html(text: str) -> str:
    """A docstring (reStructuredText) as formatted HTML: its lists, tables and literals rendered
    by docutils, system messages suppressed (a page never shows a parser's warning)."""
    from docutils.core import publish_parts

    parts = publish_parts(
        text,
        writer_name="html5",
        settings_overrides={
            "report_level": 5,
            "halt_level": 5,
            "warning_stream": False,
            "input_encoding": "unicode",
            "output_encoding": "unicode",
            "embed_stylesheet": False,
            "doctitle_xform": False,
        },
    )
    return parts["body"]


def rules_html() -> str:
    """Each claim's rule (its function's docstring), the shared definitions and the rules'
    version and hash, folded; the docstrings rendered as formatted text (``rst_html``)."""
    from fb_core.analysis import claims, claims_discrete, decide, verdicts

    fns = {1: claims_discrete.claim1, 2: claims_discrete.claim2, 3: claims_discrete.claim3, **claims.CLAIM_FUNCTIONS}
    body = "".join(
        f"<div class='fb-rule'><p><b>Claim {n}.</b></p>{rst_html(inspect.getdoc(f))}</div>" for n, f in fns.items()
    )
    body += (
        f"<div class='fb-rule'><p><b>Claim 6's learning-rate sensitivity</b> (a reading under claim 6, not a "
        f"verdict).</p>{rst_html(inspect.getdoc(claims.lr_sensitivity))}</div>"
    )
    common = "".join(
        f"<div class='fb-rule' style='font-size:0.92em'>{rst_html(inspect.getdoc(m))}</div>"
        for m in (decide, verdicts, claims, claims.check_table)
    )
    return (
        f"<details><summary><b>The rules (version {RULES_VERSION}, hash {rules_hash()}; click to open)</b>"
        f"</summary>{body}<p><b>Why Student's t over seeds.</b> {_e(WHY_T)}</p>{common}</details>"
    )


STYLE = (
    "<style>.fb-paper-here{border-left:4px solid #d0d7de;padding:0.2em 0 0.2em 0.8em;margin:0.8em 0}"
    ".fb-paper-here p{margin:0.25em 0}.fb-paper-here ul{margin:0.2em 0 0.4em 0;font-size:0.9em}"
    ".fb-paper-here summary{font-size:0.9em;cursor:pointer}"
    ".fb-paper-here .fbv{color:#fff;border-radius:4px;padding:1px 6px;white-space:nowrap;font-weight:600}"
    "</style>"
)


def paper_here_html(entries: list[dict]) -> str:
    """The entries of ``paper_here`` as the HTML block shown under a figure: the paper's
    sentence, the verdict with its budget, the one comparison that decided it, and a link to
    the claim's section of the claims page, the one place that lists every part of every rung
    (a claim sits under several figures; its numbers are written out once)."""
    blocks = []
    for e in entries:
        n = e["claim"]
        deciding = f"<p><small>Deciding: {_e(e['deciding'])}</small></p>" if e.get("deciding") else ""
        note = f"<p><small>{_e(e['note'])}</small></p>" if e["note"] else ""
        more = (
            f" <small><a href='claims.html#claim-{n}'>every part, every rung: claim {n} on the claims page</a></small>"
            if e["numbers"]
            else ""
        )
        blocks.append(
            f"<div class='fb-paper-here'><p><b>Paper</b> (claim {n}): <i>\u201c{_e(e['paper'])}"
            f"\u201d</i></p><p><b>Here</b> ({_e(e['budget'])}): {badge(e['verdict'])}"
            + (f" <small>{_e(e['reason'])}</small>" if e["reason"] else "")
            + f"{more}</p>"
            + deciding
            + note
            + "</div>"
        )
    return STYLE + "".join(blocks)
