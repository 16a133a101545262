"""The README's scorecard (issue 42): what reproduces, at the longest rung of the budget ladder,
generated from the golden file (results/verdicts.json, fb_core/results/golden.py) and never
typed by hand.

``python cli.py readme`` prints the generated block, ``--write`` puts it into README.md between
the markers ``BEGIN`` and ``END`` (the rest of the file untouched), ``--check`` exits 1 when the
README's block differs from what the golden file gives (tests/test_readme.py runs the check).
The block is a function of the golden file alone (no clock, no machine, the claims in their
order, every choice made from the file's content), so that regenerating the golden file and
then running ``--write`` is the whole update.

Which reading: the longest rung of ``fb_core.experiments.profiles.LADDER`` that the golden file
judges; a sliced rung (``long``) by its ``combined`` reading (every committed slice together),
an unsliced one by its own bundle. Claims 1-3 are exact computations on the discrete MDPs, not
read from runs: the golden file does not hold them, and the block says so.
"""

from __future__ import annotations

import difflib
import json
from collections import Counter
from dataclasses import dataclass
from pathlib import Path

from fb_core.errors import UsageError

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
BEGIN = "<!-- scorecard: generated from results/verdicts.json by `python cli.py readme --write`; do not edit -->"
END = "<!-- end of the generated scorecard -->"

#: How a verdict reads in the table (the rules' words, fb_core.analysis.verdicts; "does not hold"
#: in bold so that a claim that fails stands out).
_SHOWN = {"does not hold": "**does not hold**"}
#: The verdicts in the order the summary line counts them, each with its plural.
_PLURAL = {
    "holds": "hold",
    "does not hold": "do not hold",
    "inconclusive": "inconclusive",
    "not testable": "not testable",
}
WHAT_WIDTH = 90  # a part's words in the table, cut at this many characters
WIDTH = 96  # the block's prose lines (the table's rows are one line each)


@dataclass(frozen=True)
class Reading:
    """The golden file's reading of one rung that the README shows."""

    profile: str  # the rung (a profile of the ladder)
    source: str  # "combined" (a sliced rung's slices together) or the bundle's file name
    slices: tuple[str, ...]  # the committed slices read (empty for an unsliced rung)
    planned: tuple[str, ...]  # every slice the rung plans (empty for an unsliced rung)
    rules_version: object  # the golden file's rules version
    verdicts: tuple[dict, ...]  # the golden file's verdict records, in claim order


def load_golden(path) -> dict:
    """The golden file as a dict; UsageError (exit 2) for a missing, unreadable or foreign file."""
    path = Path(path)
    if not path.is_file():
        raise UsageError(
            f"invalid golden file {str(path)!r}: no such file (`python cli.py claims --write-golden` "
            "writes results/verdicts.json)"
        )
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, ValueError) as exc:
        raise UsageError(f"invalid golden file {str(path)!r}: not JSON ({exc})") from None
    if (
        not isinstance(data, dict)
        or not isinstance(data.get("bundles"), dict)
        or not isinstance(data.get("combined", {}), dict)
    ):
        raise UsageError(
            f"invalid golden file {str(path)!r}: no 'bundles' and 'combined' readings (fb_core/results/golden.py)"
        )
    return data


def _verdicts(entry, where: str) -> tuple[dict, ...]:
    vs = entry.get("verdicts") if isinstance(entry, dict) else None
    if not isinstance(vs, list) or not all(
        isinstance(v, dict) and isinstance(v.get("claim"), int) and isinstance(v.get("verdict"), str) for v in vs
    ):
        raise UsageError(f"invalid golden file: {where} has no list of verdicts with a claim and a verdict each")
    return tuple(sorted(vs, key=lambda v: v["claim"]))


def rung_readings(golden: dict) -> list[Reading]:
    """The golden file's reading of each rung of the ladder it judges, in ladder order: a sliced
    rung by its combined reading, an unsliced one by its own bundle (module doc)."""
    from fb_core.experiments.profiles import LADDER, PROFILES

    out = []
    for name in LADDER:
        planned = tuple(s.name for s in PROFILES[name].slices)
        combined = (golden.get("combined") or {}).get(name)
        own = golden["bundles"].get(f"{name}.tar.gz")
        if combined is not None:
            out.append(
                Reading(
                    name,
                    "combined",
                    tuple(combined.get("slices") or ()),
                    planned,
                    golden.get("rules_version"),
                    _verdicts(combined, f"combined {name}"),
                )
            )
        elif own is not None and not planned:
            out.append(
                Reading(
                    name, f"{name}.tar.gz", (), (), golden.get("rules_version"), _verdicts(own, f"bundle {name}.tar.gz")
                )
            )
    return out


def longest_reading(golden: dict) -> Reading:
    """The reading of the longest rung the golden file judges; UsageError when it judges none of
    the ladder's rungs."""
    from fb_core.experiments.profiles import LADDER

    readings = rung_readings(golden)
    if not readings:
        raise UsageError("invalid golden file: it judges no rung of the ladder (" + ", ".join(LADDER) + ")")
    return readings[-1]


def budget_text(r: Reading) -> str:
    """The budget most of a reading's verdicts were judged at (ties: the first in text order)."""
    budgets = Counter(v.get("budget") for v in r.verdicts if v.get("budget"))
    return min(budgets.items(), key=lambda kv: (-kv[1], kv[0]))[0] if budgets else "at a budget not recorded"


def tally(r: Reading) -> str:
    """'5 hold, 4 do not hold, 3 inconclusive, 1 not testable'."""
    counts = Counter(v["verdict"] for v in r.verdicts)
    return ", ".join(
        [f"{counts[k]} {_PLURAL[k] if counts[k] != 1 else k}" for k in _PLURAL if counts.get(k)]
        + [f"{c} {k}" for k, c in sorted(counts.items()) if k not in _PLURAL]
    )


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ").strip()


def _what(p: dict) -> str:
    text = f"{p.get('part')} {p.get('what')}"
    return text if len(text) <= WHAT_WIDTH else text[: WHAT_WIDTH - 3].rstrip() + "..."


def deciding_text(v: dict) -> str:
    """The table's last column: which parts decided the verdict, from the record alone. Does not
    hold: the parts decided against; holds: how many parts, all for; inconclusive: the first
    undecided part and why; not testable: what the record says."""
    parts = v.get("parts") or []
    by = Counter(p.get("outcome") for p in parts)
    n = len(parts)
    if not parts:
        return "no part could be judged at this rung" if v["verdict"] == "not testable" else ""
    if v["verdict"] == "does not hold":
        against = [p for p in parts if p.get("outcome") == "against"]
        shown = "; ".join(_what(p) for p in against[:2]) + ("; ..." if len(against) > 2 else "")
        return (
            f"{len(against)} of {n} part{'s' if n != 1 else ''} against: {shown}"
            if against
            else f"{by.get('for', 0)} of {n} parts for"
        )
    if v["verdict"] == "holds":
        if by.get("for", 0) == n:
            return "its one part for" if n == 1 else f"all {n} parts for"
        return f"{by.get('for', 0)} of {n} parts for"
    first = next((p for p in parts if p.get("outcome") != "for"), parts[0])
    why = f" ({first['reason']})" if first.get("reason") else ""
    head = "" if n == 1 else f"{by.get('for', 0)} of {n} parts for; "
    return f"{head}{first.get('outcome')}: {_what(first)}{why}"


def _wrap(text: str, indent: str = "") -> list[str]:
    """A paragraph as lines of at most WIDTH characters (the README's own width)."""
    import textwrap

    return textwrap.wrap(text, WIDTH, subsequent_indent=indent, break_long_words=False, break_on_hyphens=False)


def _join(names) -> str:
    names = list(names)
    return ", ".join(names[:-1]) + " and " + names[-1] if len(names) > 1 else "".join(names)


def render(golden: dict) -> str:
    """The README's generated block, markers included (deterministic: module doc)."""
    from fb_core.analysis.claims_discrete import CLAIMS

    readings = rung_readings(golden)
    r = longest_reading(golden)
    budget = budget_text(r)
    if r.source == "combined":
        missing = [s for s in r.planned if s not in r.slices]
        where = (
            f"read across all {len(r.slices)} of its slices together"
            if not missing
            else f"read across its {len(r.slices)} committed slices of {len(r.planned)} together "
            f"({_join(missing)} not yet committed)"
        )
    else:
        where = f"read from results/{r.source}"
    lines = [
        BEGIN,
        *_wrap(
            f"The **{r.profile}** rung, {where}, {budget}; rules version {r.rules_version}. "
            f"Of claims {r.verdicts[0]['claim']}-{r.verdicts[-1]['claim']}: {tally(r)}. "
            "Claims 1-3 are exact computations on the discrete MDPs, checked on the book's claims page."
        ),
        "",
        "| # | The paper says | Here | Deciding parts |",
        "|---:|---|---|---|",
    ]
    for v in r.verdicts:
        shown = _SHOWN.get(v["verdict"], v["verdict"]) + (f" ({v['reason']})" if v.get("reason") else "")
        lines.append(
            f"| {v['claim']} | {_cell(CLAIMS.get(v['claim'], ''))} | {_cell(shown)} | {_cell(deciding_text(v))} |"
        )
    from fb_core.experiments.profiles import LADDER

    lines += [
        "",
        *_wrap(
            "The budget ladder against the paper's (each rung's verdicts of claims "
            f"{r.verdicts[0]['claim']}-{r.verdicts[-1]['claim']} from the golden file):"
        ),
        "",
    ]
    judged = {x.profile: x for x in readings}
    for name in LADDER:
        x = judged.get(name)
        lines += _wrap(
            f"- **{name}**: "
            + (f"{budget_text(x)}: {tally(x)}" if x is not None else "no committed bundle, not judged here"),
            indent="  ",
        )
    lines += [
        "",
        *_wrap(
            "Each part's numbers (the difference, its 95 % interval over seeds, the threshold) and "
            "the other rungs beside this one are on the book's claims page. This block is generated: "
            "`python cli.py readme --write` after `python cli.py claims --write-golden`."
        ),
        END,
    ]
    return "\n".join(lines)


def _block(text: str, where: str) -> tuple[int, int]:
    """(start, end) offsets of the generated block, markers included; UsageError when the
    markers are missing, repeated or out of order."""
    if text.count(BEGIN) != 1 or text.count(END) != 1 or text.index(BEGIN) > text.index(END):
        raise UsageError(f"invalid README {where!r}: it needs the line {BEGIN!r} once, then {END!r} once")
    return text.index(BEGIN), text.index(END) + len(END)


def shown(path) -> str:
    """A path as messages show it: relative to the repository when inside it."""
    path = Path(path)
    try:
        return path.resolve().relative_to(ROOT).as_posix()
    except ValueError:
        return str(path)


def read_readme(path) -> str:
    path = Path(path)
    if not path.is_file():
        raise UsageError(f"invalid README {str(path)!r}: no such file")
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise UsageError(f"invalid README {str(path)!r}: not UTF-8 text") from None


def differences(readme_text: str, golden: dict, where: str = "README.md") -> list[str]:
    """The unified diff (lines) of the README's block against the golden file's; empty: equal."""
    a, b = _block(readme_text, where)
    have, want = readme_text[a:b], render(golden)
    if have == want:
        return []
    return list(
        difflib.unified_diff(
            have.splitlines(), want.splitlines(), f"{where} (now)", "from the golden file", lineterm=""
        )
    )


def updated(readme_text: str, golden: dict, where: str = "README.md") -> str:
    """The README's text with its block regenerated."""
    a, b = _block(readme_text, where)
    return readme_text[:a] + render(golden) + readme_text[b:]


def table_verdicts(readme_text: str, where: str = "README.md") -> dict[int, str]:
    """{claim: the verdict cell's text} of the README's table, as a reader sees it (bold marks
    dropped), for a check that reads the table rather than the block's bytes."""
    a, b = _block(readme_text, where)
    out = {}
    for line in readme_text[a:b].splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split(" | ")]
        if line.startswith("| ") and cells and cells[0].isdigit():
            out[int(cells[0])] = cells[2].replace("**", "")
    return out


def check_readme(readme=README, golden=None) -> list[str]:
    """The differences (a unified diff) between the README's block and the golden file's
    (default: results/verdicts.json); empty when they agree. UsageError for bad input."""
    from fb_core.results.golden import GOLDEN

    text = read_readme(readme)
    return differences(text, load_golden(golden or GOLDEN), str(readme))


def write_readme(readme=README, golden=None) -> bool:
    """Regenerate the README's block from the golden file (every input checked first; the rest
    of the README untouched); True when the file changed."""
    from fb_core.io import atomic_write_text
    from fb_core.results.golden import GOLDEN

    text = read_readme(readme)
    new = updated(text, load_golden(golden or GOLDEN), str(readme))
    if new == text:
        return False
    atomic_write_text(readme, new)
    return True
