"""Figures and tables of seatfit results (matplotlib ``Figure`` objects, no pyplot state)."""

from seatfit.reports._cohort_html import cohort_html, wins_markdown, write_cohort_report
from seatfit.reports._estimate_figure import estimate_figure
from seatfit.reports._figure import figure_path, new_figure, save_figure
from seatfit.reports._fit_figure import fit_figure
from seatfit.reports._fit_report import PARAMETER_COLUMNS, fit_html, fit_text, parameter_rows
from seatfit.reports._folders import parameters_csv, write_fit, write_ranking, write_summary
from seatfit.reports._html import figure_bytes, figure_files, report_html, write_report
from seatfit.reports._model_figures import seat_to_head_figure, segment_transmissibility_figure
from seatfit.reports._palette import model_color
from seatfit.reports._report_figures import (
    comparison_figure,
    correlation_figure,
    multistart_figure,
    report_figures,
    segments_figure,
)
from seatfit.reports._schematic import schematic_figure, schematic_layout
from seatfit.reports._tables import (
    PRECISION,
    Html,
    format_number,
    format_value,
    formatted_ranking,
    html_table,
    ranking_csv,
    ranking_latex,
    ranking_markdown,
    ranking_text,
    summary_csv,
    summary_dataframe,
    summary_markdown,
)

__all__ = [
    "PARAMETER_COLUMNS",
    "PRECISION",
    "Html",
    "cohort_html",
    "comparison_figure",
    "correlation_figure",
    "estimate_figure",
    "figure_bytes",
    "figure_files",
    "figure_path",
    "fit_figure",
    "fit_html",
    "fit_text",
    "format_number",
    "format_value",
    "formatted_ranking",
    "html_table",
    "model_color",
    "multistart_figure",
    "new_figure",
    "parameter_rows",
    "parameters_csv",
    "ranking_csv",
    "ranking_latex",
    "ranking_markdown",
    "ranking_text",
    "report_figures",
    "report_html",
    "save_figure",
    "schematic_figure",
    "schematic_layout",
    "seat_to_head_figure",
    "segment_transmissibility_figure",
    "segments_figure",
    "summary_csv",
    "summary_dataframe",
    "summary_markdown",
    "wins_markdown",
    "write_cohort_report",
    "write_fit",
    "write_ranking",
    "write_report",
    "write_summary",
]
