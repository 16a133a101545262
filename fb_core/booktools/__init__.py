"""The book's machinery, one job per module:

- ``build``: the table of contents, executing the notebooks with papermill, the training a
  book needs first, and the strict jupyter-book build (``run_figures``, ``build_book``);
- ``browser``: the built book in headless Chromium: the reader's checks and screenshots;
- ``display``: the display kit the notebooks call (figures with captions and CSVs, HTML
  tables, computed text, the Paper / Here results and departures from the paper);
- ``records``: provenance: the footer every page ends with and the page records;
- ``pages``: a figure page's opening (``open_figure_page``: the training its rung needs, the rung
  it leads with) and closing (``close_figure_page``: the regenerated rung, the provenance footer).

The notebooks' kit is offered here too (``from fb_core.booktools import show_figure,
provenance``); the CLI and the tests import ``build`` and ``browser`` by name.
"""

from fb_core.booktools.display import (
    SEEDS,
    describe,
    grid_records,
    show_departures,
    show_figure,
    show_header,
    show_ladder,
    show_landscape,
    show_overview,
    show_paper_here,
    show_rung,
    show_rung_so_far,
    show_summary,
    show_table,
    show_text,
)
from fb_core.booktools.records import page_records, provenance, provenance_record, tidy_records

#: the notebooks' kit, offered here (re-exported)
__all__ = [
    "SEEDS",
    "describe",
    "grid_records",
    "show_departures",
    "show_figure",
    "show_header",
    "show_ladder",
    "show_landscape",
    "show_overview",
    "show_paper_here",
    "show_rung",
    "show_rung_so_far",
    "show_summary",
    "show_table",
    "show_text",
    "page_records",
    "provenance",
    "provenance_record",
    "tidy_records",
]
