"""Analysis: tidy tables read from the run store, statistics over seeds (Student-t
intervals from scipy), the generated hyperparameter table, and the verdicts on the claims."""

from fb_core.analysis.stats import aggregate, mean_ci, select, table_text, welch_t
from fb_core.analysis.tables import (
    coverage_data,
    curves_table,
    effective_discount,
    effective_horizon,
    figure_table,
    missing_runs,
    page_header,
    runs_table,
)

__all__ = [
    "aggregate",
    "mean_ci",
    "select",
    "table_text",
    "welch_t",
    "coverage_data",
    "curves_table",
    "effective_discount",
    "effective_horizon",
    "figure_table",
    "missing_runs",
    "page_header",
    "runs_table",
]
