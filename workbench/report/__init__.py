"""HTML reports: one self-contained page per run or per solver comparison.

``render_run`` and ``render_comparison`` write ``index.html``;
``comparison_table`` gives the per-solver statistics the comparison shows
(defined in :mod:`workbench.report.statistics` and ``docs/reports.md``).
"""

from __future__ import annotations

from workbench.report.render import (
    render_comparison,
    render_doe,
    render_fitting,
    render_run,
    render_sampling,
    render_sensitivity,
)
from workbench.report.statistics import comparison_table

__all__ = ["comparison_table", "render_comparison", "render_doe", "render_fitting", "render_run",
           "render_sampling", "render_sensitivity"]
