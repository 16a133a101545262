"""HTML tables that fit a phone's text column: below 600 px each row becomes a block of
"header: value" lines (its cells carry their column's header as data-label), so that no table
scrolls sideways inside a 358 px column (issue 39); on a wider screen a plain table."""

from __future__ import annotations

import html
import re

PHONE_MAX_PX = 600


def stacked_css(cls: str) -> str:
    """The style that stacks table `cls` on a phone."""
    c = f"table.{cls}"
    return (f"<style>@media (max-width:{PHONE_MAX_PX}px){{{c},{c} tbody,{c} tr,{c} td{{display:block;width:auto}}"
            f"{c} tr:first-child{{display:none}}{c} tr{{border-top:1px solid #d0d7de;padding:4px 0}}"
            f"{c} td{{border:none;padding:1px 4px}}{c} td::before{{content:attr(data-label) ': ';font-weight:600}}}}"
            "</style>")


def stack_on_phone(table_html: str, cls: str) -> str:
    """A table's HTML (a header row of <th>, then rows of <td>) with each <td> labelled by its
    column's header and `cls` added to the table, and the style that stacks it on a phone."""
    heads = [re.sub(r"<[^>]+>", "", h).strip() for h in re.findall(r"<th[^>]*>(.*?)</th>", table_html, flags=re.S)]

    def label_row(m):
        cells = iter(heads)
        return re.sub(r"<td(?=[\s>])", lambda _: f"<td data-label='{html.escape(next(cells, ''), quote=True)}'",
                      m.group(0))

    out = re.sub(r"<tr>(?:(?!</tr>).)*<td.*?</tr>", label_row, table_html, flags=re.S)
    out = re.sub(r"<table(?: class='([^']*)')?", lambda m: f"<table class='{((m.group(1) or '') + ' ' + cls).strip()}'",
                 out, count=1)
    return stacked_css(cls) + out
