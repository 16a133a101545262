"""HTML tables that fit a phone's text column: below 600 px each row becomes a block of
"header: value" lines (its cells carry their column's header as data-label), so that no table
scrolls sideways inside a 358 px column (issue 39); on a wider screen a plain table."""

from __future__ import annotations

import html
import re

PHONE_MAX_PX = 600


def stacked_css(cls: str, header: str = "tr:first-child") -> str:
    """The style that stacks table `cls` on a phone; `header`: the selector of its header row
    under the table (hidden there: each cell carries its header)."""
    c = f"table.{cls}"
    return (
        f"<style>@media (max-width:{PHONE_MAX_PX}px){{"
        f"{c},{c} tbody,{c} tr,{c} td,{c} caption{{display:block;width:auto}}"
        f"{c} {header}{{display:none}}{c} tr{{border-top:1px solid #d0d7de;padding:4px 0}}"
        f"{c} td{{border:none;padding:1px 4px}}{c} td::before{{content:attr(data-label) ': ';font-weight:600}}}}"
        "</style>"
    )


def stack_on_phone(table_html: str, cls: str) -> str:
    """A table's HTML (a header row of <th>, then rows of <td>) with each <td> labelled by its
    column's header and `cls` added to the table, and the style that stacks it on a phone."""
    heads = [
        re.sub(r"<[^>]+>", "", h).strip() for h in re.findall(r"<th(?:\s[^>]*)?>(.*?)</th>", table_html, flags=re.S)
    ]

    def label_row(m):
        cells = iter(heads)
        return re.sub(
            r"<td(?=[\s>])", lambda _: f"<td data-label='{html.escape(next(cells, ''), quote=True)}'", m.group(0)
        )

    out = re.sub(r"<tr>(?:(?!</tr>).)*<td.*?</tr>", label_row, table_html, flags=re.S)
    out = re.sub(
        r"<table(?: class='([^']*)')?",
        lambda m: f"<table class='{((m.group(1) or '') + ' ' + cls).strip()}'",
        out,
        count=1,
    )
    return stacked_css(cls) + out


#: The class of a pandas Styler table stacked on a phone (`stack_styler_on_phone`).
STYLER_STACK_CLASS = "fb-stackt"


def stack_styler_on_phone(table_html: str, cls: str = STYLER_STACK_CLASS, min_columns: int = 4) -> str:
    """A pandas Styler table's HTML (<thead> of <th class="col_heading ... colN">, <tbody> rows of
    <td class="data rowR colN">) stacked on a phone like `stack_on_phone`: each <td> labelled by
    its column's header (the last header row), `cls` added to the table's class, its <thead> hidden
    there. A table of fewer than `min_columns` columns fits a phone's column as it is and is
    returned unchanged."""
    heads = {}
    for attrs, text in re.findall(r"<th((?:\s[^>]*)?)>(.*?)</th>", table_html, flags=re.S):
        m = re.search(r"\bcol_heading\b[^\"']*\bcol(\d+)\b", attrs)
        if m:
            heads[int(m.group(1))] = re.sub(r"<[^>]+>", "", text).strip()
    if len(heads) < min_columns:
        return table_html

    def label(m):
        col = re.search(r"\bcol(\d+)\b", m.group(1))
        head = heads.get(int(col.group(1)), "") if col else ""
        return f"<td data-label='{html.escape(head, quote=True)}'{m.group(1)}>"

    out = re.sub(r"<td((?:\s[^>]*)?)>", label, table_html)
    out, n = re.subn(
        r"(<table[^>]*\bclass=)(['\"])([^'\"]*)\2",
        lambda m: f"{m.group(1)}{m.group(2)}{m.group(3)} {cls}{m.group(2)}",
        out,
        count=1,
    )
    if not n:
        out = re.sub(r"<table", f"<table class='{cls}'", out, count=1)
    return stacked_css(cls, "thead") + out
