"""The ranking table as text: Markdown, LaTeX (booktabs), CSV and HTML.

Every number is formatted once, by :func:`format_value` at the precision of
:data:`PRECISION`, and every rendering shows those same strings, so the Markdown, the
LaTeX, the CSV and the HTML report agree to the character. Precision (``fixed d``:
``d`` decimals; ``significant d``: ``d`` significant digits):

================================================  =====================
fit %                                             fixed 2
R^2                                               fixed 4
RMSE, maximum error, hold-out error               significant 4
AIC, AICc, BIC, delta AICc                        fixed 2
peak frequencies (Hz)                             fixed 2
peak values                                       fixed 3
Akaike weight                                     significant 3
================================================  =====================

Non-finite values print as ``inf``, ``-inf`` and ``nan``. The full-precision numbers
are in ``ranking.json`` and each model's ``fit.json``; the CSV holds the rounded
strings of the other tables (with machine column names), so that it matches them.
"""

from __future__ import annotations

import html
import math
import textwrap
from dataclasses import dataclass

from seatfit._io import csv_text
from seatfit.reports._palette import model_color
from seatfit.results import COLUMNS

#: How each numeric column is rounded: ("fixed", decimals) or ("significant", digits).
PRECISION = {
    "fit_percent": ("fixed", 2),
    "r_squared": ("fixed", 4),
    "rmse": ("significant", 4),
    "max_error": ("significant", 4),
    "aic": ("fixed", 2),
    "aicc": ("fixed", 2),
    "bic": ("fixed", 2),
    "holdout_error": ("significant", 4),
    "peak_frequency_data_hz": ("fixed", 2),
    "peak_frequency_model_hz": ("fixed", 2),
    "peak_value_data": ("fixed", 3),
    "peak_value_model": ("fixed", 3),
    "delta_aicc": ("fixed", 2),
    "akaike_weight": ("significant", 3),
}
#: Integer and text columns (printed as they are).
INTEGER_COLUMNS = ("rank", "dof", "free_parameters")
TEXT_COLUMNS = ("model", "identifiability", "confirmed")

#: Column headings (Markdown/HTML, LaTeX); ``{unit}`` is the first response's unit.
LABELS = {
    "rank": ("rank", "Rank"),
    "model": ("model", "Model"),
    "dof": ("DOF", "DOF"),
    "free_parameters": ("free parameters", "$k$"),
    "fit_percent": ("fit %", r"Fit (\%)"),
    "r_squared": ("R²", "$R^2$"),
    "rmse": ("RMSE ({unit})", "RMSE ({unit})"),
    "max_error": ("max error ({unit})", "Max.\\ error ({unit})"),
    "aic": ("AIC", "AIC"),
    "aicc": ("AICc", "AICc"),
    "bic": ("BIC", "BIC"),
    "holdout_error": ("hold-out error", "Hold-out"),
    "peak_frequency_data_hz": ("peak f data (Hz)", "$f_\\mathrm{peak}$ data (Hz)"),
    "peak_frequency_model_hz": ("peak f model (Hz)", "$f_\\mathrm{peak}$ model (Hz)"),
    "peak_value_data": ("peak data", "Peak data"),
    "peak_value_model": ("peak model", "Peak model"),
    "identifiability": ("identified", "Identified"),
    "confirmed": ("optimum confirmed", "Confirmed"),
    "delta_aicc": ("ΔAICc", "$\\Delta$AICc"),
    "akaike_weight": ("Akaike weight", "$w$"),
}


def format_value(column: str, value) -> str:
    """The one string every table shows for ``value`` in ``column`` (see the module)."""
    if column in TEXT_COLUMNS:
        return str(value)
    if column in INTEGER_COLUMNS:
        return str(int(value))
    return format_number(value, *PRECISION[column])


def format_number(value, style: str, digits: int) -> str:
    """``value`` rounded as ``("fixed", decimals)`` or ``("significant", digits)``."""
    if value is None:
        return "-"
    value = float(value)
    if not math.isfinite(value):
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    text = f"{value:.{digits}f}" if style == "fixed" else f"{value:.{digits}g}"
    # A value that rounds to zero prints as 0, not -0.00.
    return text[1:] if text.startswith("-") and float(text) == 0 else text


@dataclass(frozen=True)
class Table:
    """Formatted cells of a table: machine ``columns``, headings, one tuple per row."""

    columns: tuple[str, ...]
    labels: tuple[str, ...]
    latex_labels: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]
    numeric: tuple[bool, ...]
    models: tuple[str, ...]  # the model of each row, for its colour


def _unit_text(ranking) -> str:
    results = list(ranking.results.values())
    unit = results[0].goodness[0].unit if results else ""
    return "-" if unit in ("", "dimensionless", "-") else unit


def ranking_table(ranking) -> Table:
    """The ranking's rows (ordered by rank), every cell formatted by :func:`format_value`."""
    unit = _unit_text(ranking)
    rows = sorted(ranking.rows, key=lambda r: r["rank"])
    return Table(
        columns=COLUMNS,
        labels=tuple(LABELS[c][0].replace("{unit}", unit) for c in COLUMNS),
        latex_labels=tuple(LABELS[c][1].replace("{unit}", latex_escape(unit)) for c in COLUMNS),
        rows=tuple(tuple(format_value(c, r[c]) for c in COLUMNS) for r in rows),
        numeric=tuple(c not in TEXT_COLUMNS for c in COLUMNS),
        models=tuple(r["model"] for r in rows),
    )


def formatted_ranking(ranking):
    """The ranking table as a pandas DataFrame of the formatted strings."""
    import pandas as pd

    table = ranking_table(ranking)
    return pd.DataFrame(list(table.rows), columns=list(table.columns))


def ranking_caption(ranking) -> str:
    """One sentence saying what the table ranks, by what, on which data."""
    return (
        f"Models ranked by {criterion_label(ranking.criterion)} on "
        f"{_dataset_and_responses(ranking, 'fitted to')}; "
        + (
            f"hold-out error over {ranking.holdout_bands} frequency bands; "
            if ranking.holdout_bands
            else "no hold-out error; "
        )
        + f"{ranking.starts} starts per search round, seed {ranking.seed}."
        + "".join(f" {line}" for line in ranking.verdict)
    )


def _dataset_and_responses(table, verb: str) -> str:
    """``dataset 'NAME' (sha256 ...), VERB KEYS; fit %, ... are of FIRST``."""
    ds = table.dataset
    first = table.responses[0] if table.responses else "-"
    return (
        f"dataset '{ds.get('name', '')}' (sha256 {str(ds.get('sha256', ''))[:12]}), {verb} "
        f"{', '.join(table.responses)}; fit %, R², errors and peaks are of {first}"
    )


def criterion_label(criterion: str) -> str:
    return {
        "aicc": "AICc",
        "aic": "AIC",
        "bic": "BIC",
        "holdout": "hold-out error",
        "fit": "fit %",
    }.get(criterion, criterion)


def to_markdown(table: Table, caption: str | None = None) -> str:
    """A GitHub-flavoured pipe table, numbers right-aligned, after an optional caption."""

    def line(cells):
        return "| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |"

    rule = ["---:" if n else ":---" for n in table.numeric]
    body = [line(table.labels), "| " + " | ".join(rule) + " |"]
    body += [line(row) for row in table.rows]
    head = f"{caption}\n\n" if caption else ""
    return head + "\n".join(body) + "\n"


def latex_escape(text: str) -> str:
    """``text`` with LaTeX's special characters escaped (for names and units)."""
    out = []
    for ch in text:
        if ch in "&%$#_{}":
            out.append("\\" + ch)
        elif ch == "~":
            out.append("\\textasciitilde{}")
        elif ch == "^":
            out.append("\\textasciicircum{}")
        elif ch == "\\":
            out.append("\\textbackslash{}")
        elif ch == "²":
            out.append("\\textsuperscript{2}")
        elif ch == "Δ":
            out.append("$\\Delta$")
        else:
            out.append(ch)
    return "".join(out)


def _latex_cell(cell: str, numeric: bool) -> str:
    if not numeric:
        return latex_escape(cell)
    if cell in ("inf", "-inf"):
        return "$" + cell.replace("inf", "\\infty") + "$"
    # A minus sign, not a hyphen; "r/k" identifiability cells stay text.
    return f"${cell}$" if cell.startswith("-") else latex_escape(cell)


def to_latex(table: Table, caption: str = "", label: str = "tab:seatfit-ranking") -> str:
    """A booktabs table (needs ``\\usepackage{booktabs,graphicx}``), scaled to the line."""
    spec = "".join("r" if n else "l" for n in table.numeric)
    rows = [
        " & ".join(_latex_cell(c, n) for c, n in zip(row, table.numeric, strict=True)) + r" \\"
        for row in table.rows
    ]
    return "\n".join(
        [
            "% seatfit ranking table; needs \\usepackage{booktabs} and \\usepackage{graphicx}",
            "\\begin{table}[htbp]",
            "\\centering",
            f"\\caption{{{latex_escape(caption)}}}",
            f"\\label{{{label}}}",
            "\\resizebox{\\linewidth}{!}{%",
            f"\\begin{{tabular}}{{{spec}}}",
            "\\toprule",
            " & ".join(table.latex_labels) + r" \\",
            "\\midrule",
            *rows,
            "\\bottomrule",
            "\\end{tabular}}",
            "\\end{table}",
            "",
        ]
    )


def to_csv(table: Table) -> str:
    """CSV with the machine column names and the formatted cells (:func:`csv_text`)."""
    return csv_text(table.columns, table.rows)


class Html(str):
    """A table cell that is HTML already: :func:`html_table` does not escape it."""


def html_table(labels, rows, numeric=None, *, attributes: str = "", row_attributes=None) -> str:
    """An HTML table: one heading per ``labels`` entry, one ``<tr>`` per row of ``rows``.

    Cells are text, escaped here, unless :class:`Html`. With ``numeric`` (one flag per
    column) every heading and cell has the class ``num`` or ``text``; ``attributes``
    goes into the ``<table>`` tag and ``row_attributes[i]`` into row ``i``'s ``<tr>``
    (each with its leading space).
    """

    def tag(name: str, i: int) -> str:
        return name if numeric is None else f'{name} class="{"num" if numeric[i] else "text"}"'

    def cell(value) -> str:
        return value if isinstance(value, Html) else html.escape(str(value))

    head = "".join(f"<{tag('th', i)}>{html.escape(label)}</th>" for i, label in enumerate(labels))
    body = "".join(
        f"<tr{row_attributes[r] if row_attributes else ''}>"
        + "".join(f"<{tag('td', i)}>{cell(c)}</td>" for i, c in enumerate(row))
        + "</tr>"
        for r, row in enumerate(rows)
    )
    return f"<table{attributes}><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def to_html(table: Table, table_id: str) -> str:
    """An HTML table; each row carries ``data-model`` and the model's colour swatch."""
    model_column = table.columns.index("model") if "model" in table.columns else None
    rows = []
    for model, row in zip(table.models, table.rows, strict=True):
        row = list(row)
        if model_column is not None:
            row[model_column] = Html(
                f'<span class="swatch" style="background:{model_color(model)}"></span>'
                + html.escape(row[model_column])
            )
        rows.append(row)
    return html_table(
        table.labels,
        rows,
        table.numeric,
        attributes=f' id="{html.escape(table_id)}" class="data"',
        row_attributes=[f' data-model="{html.escape(m)}"' for m in table.models],
    )


def ranking_markdown(ranking, caption: str | None = None) -> str:
    """``ranking.md``: the caption, then the ranking as a Markdown table."""
    return to_markdown(ranking_table(ranking), caption or ranking_caption(ranking))


#: What ``seatfit rank`` prints on a terminal, in :data:`TERMINAL_WIDTH` characters;
#: the files keep every column.
TERMINAL_COLUMNS = (
    "rank",
    "model",
    "fit_percent",
    "aicc",
    "delta_aicc",
    "akaike_weight",
    "holdout_error",
    "confirmed",
)
TERMINAL_WIDTH = 100


def ranking_text(ranking, caption: str | None = None) -> str:
    """The compact ranking for a terminal: the caption wrapped to
    :data:`TERMINAL_WIDTH` characters, then the :data:`TERMINAL_COLUMNS` as aligned
    plain text (numbers right-aligned), cells as in every other table."""
    table = ranking_table(ranking)
    keep = [table.columns.index(c) for c in TERMINAL_COLUMNS]
    numeric = [table.numeric[i] for i in keep]
    lines = [[table.labels[i] for i in keep]] + [[row[i] for i in keep] for row in table.rows]
    widths = [max(len(line[j]) for line in lines) for j in range(len(keep))]

    def aligned(cells):
        columns = zip(cells, widths, numeric, strict=True)
        padded = (c.rjust(w) if n else c.ljust(w) for c, w, n in columns)
        return "  ".join(padded).rstrip()

    text = textwrap.fill(caption or ranking_caption(ranking), TERMINAL_WIDTH)
    return text + "\n\n" + "\n".join(aligned(cells) for cells in lines) + "\n"


def ranking_latex(ranking, caption: str | None = None) -> str:
    """``ranking.tex``: the ranking as a booktabs table with its caption."""
    return to_latex(ranking_table(ranking), caption or ranking_caption(ranking))


def evaluation_caption(evaluation) -> str:
    """One sentence saying what an evaluation's table (same columns) compares."""
    return (
        f"Given parameter sets (not fitted) ranked by {criterion_label(evaluation.criterion)} "
        f"on {_dataset_and_responses(evaluation, 'assessed on')}; free parameters 0 unless "
        "a saved fit of these data (no hold-out error or identifiability: nothing is "
        "refitted)."
    )


def ranking_csv(ranking) -> str:
    """``ranking.csv``: the ranking's formatted cells under the machine column names."""
    return to_csv(ranking_table(ranking))


def summary_table(rankings) -> Table:
    """Rank of each model (rows) on each dataset (columns) from ``{label: Ranking}``.

    A model not ranked on a dataset shows ``-``. Rows follow the order in which
    models first appear.
    """
    labels = list(rankings)
    models = list(dict.fromkeys(r["model"] for rk in rankings.values() for r in rk.rows))
    ranks = {
        label: {r["model"]: format_value("rank", r["rank"]) for r in rk.rows}
        for label, rk in rankings.items()
    }
    columns = ("model", *labels)
    return Table(
        columns=columns,
        labels=columns,
        latex_labels=tuple(latex_escape(c) for c in columns),
        rows=tuple(tuple([m] + [ranks[label].get(m, "-") for label in labels]) for m in models),
        numeric=(False, *([True] * len(labels))),
        models=tuple(models),
    )


def summary_dataframe(rankings):
    """Rank of each model (index) on each dataset (columns) as a pandas DataFrame
    (``<NA>`` where a model was not ranked on a dataset)."""
    import pandas as pd

    table = summary_table(rankings)
    frame = pd.DataFrame(list(table.rows), columns=list(table.columns)).set_index("model")
    return frame.replace("-", pd.NA).astype("Int64")


def summary_caption(rankings) -> str:
    criteria = sorted({criterion_label(rk.criterion) for rk in rankings.values()})
    return (
        f"Rank of each model (1 = best by {', '.join(criteria)}) on each of "
        f"{len(rankings)} datasets."
    )


def summary_markdown(rankings) -> str:
    """``summary.md``: the rank of each model on each dataset."""
    return to_markdown(summary_table(rankings), summary_caption(rankings))


def summary_csv(rankings) -> str:
    """``summary.csv``: the rank of each model on each dataset."""
    return to_csv(summary_table(rankings))
