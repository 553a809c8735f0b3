"""The cohort page: one self-contained HTML file (PNG data URIs, inline style, no scripts).

Sections: the datasets and what failed; the wins table (per model, datasets where it
ranks first by AICc and within ΔAICc 2 of the first); the small multiples (every
dataset's data and its best fit); per model the parameter distributions (strip and
box plot) and the population table; the options, seed and versions. Numbers are
shown by :func:`~seatfit.reports.format_number` (4 significant digits); the CSV
tables next to the page hold them in full.
"""

from __future__ import annotations

from pathlib import Path

from seatfit._io import write_text
from seatfit.reports._cohort_figures import (
    MAX_PANELS,
    distribution_figure,
    small_multiples_figure,
)
from seatfit.reports._html import STYLE, _e, facts_table, figure_files, figure_html
from seatfit.reports._palette import model_color
from seatfit.reports._tables import Table, format_number, to_html, to_markdown

#: ``id`` of the wins table in the cohort page.
WINS_TABLE_ID = "wins-table"
POPULATION_SHOWN = ("n", "mean", "sd", "cv", "median", "iqr", "min", "max")
POPULATION_COUNTS = ("undetermined", "fixed", "unconverged")


def wins_table(cohort) -> Table:
    """The wins of each model, as a table of strings."""
    columns = ("model", "datasets", "first", "within_2")
    rows = cohort.wins()
    return Table(
        columns=columns,
        labels=("model", "datasets fitted", "first by AICc", "within ΔAICc 2"),
        latex_labels=columns,
        rows=tuple(tuple(str(r[c]) for c in columns) for r in rows),
        numeric=(False, True, True, True),
        models=tuple(r["model"] for r in rows),
    )


def wins_markdown(cohort) -> str:
    """The wins table in Markdown, after a one-line caption."""
    caption = (
        f"Wins over {len(cohort.results)} datasets: models ranked first by AICc, and "
        "within ΔAICc 2 of the first."
    )
    return to_markdown(wins_table(cohort), caption)


def population_table(cohort, model) -> Table:
    rows = [r for r in cohort.population() if r["model"] == model.name]
    columns = ("parameter", "unit", *POPULATION_SHOWN, *POPULATION_COUNTS)

    def text(row, column):
        value = row.get(column)
        if column in ("parameter", "unit") or column in POPULATION_COUNTS or column == "n":
            return str(value)
        return format_number(value, "significant", 4) if value is not None else "-"

    return Table(
        columns=columns,
        labels=columns,
        latex_labels=columns,
        rows=tuple(tuple(text(r, c) for c in columns) for r in rows),
        numeric=tuple(c not in ("parameter", "unit") for c in columns),
        models=tuple(model.name for _ in rows),
    )


def cohort_html(cohort) -> str:
    """The cohort page as one HTML document."""
    shown = min(len([f for f in cohort.results.values() if f]), MAX_PANELS)
    wins = cohort.wins()
    leader = max(wins, key=lambda r: r["first"])["model"] if wins else "-"
    parts = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        "<title>seatfit cohort</title>",
        f"<style>{STYLE}</style></head><body>",
        f"<h1>Cohort of {len(cohort.labels)} datasets, {len(cohort.models)} models</h1>",
        f"<p>Every dataset fitted with every model by the default protocol "
        f"({cohort.options['starts']} starts, seed {cohort.options['seed']}, responses "
        f"{_e(', '.join(cohort.options['responses']))}). Ranked first by AICc most often: "
        f"<strong>{_e(leader)}</strong>.</p>",
        _datasets_section(cohort),
        '<section id="wins"><h2>Wins</h2>',
        f'<div class="scroll">{to_html(wins_table(cohort), WINS_TABLE_ID)}</div></section>',
        '<section id="subjects"><h2>Every dataset and its best fit</h2>',
        figure_html(
            figure_files(small_multiples_figure(cohort), ("png",))["png"],
            f"Data (black, grey band +/- 1 SD) and the curve of the model ranked first by AICc "
            f"(its colour), first fitted response; {shown} of {len(cohort.results)} datasets",
        ),
        "</section>",
    ]
    for model in cohort.models:
        color = model_color(model.name)
        table_id = f"population-{model.name}"
        parts += [
            f'<section class="model" id="model-{_e(model.name)}" '
            f'style="border-left-color:{color}">',
            f'<h2><span class="swatch" style="background:{color}"></span>{_e(model.name)}</h2>',
            figure_html(
                figure_files(distribution_figure(cohort, model), ("png",))["png"],
                f"{model.name}: each determined parameter over the datasets, divided by its "
                "median (box: quartiles, whiskers: 1.5 IQR; dots: datasets)",
            ),
            "<p>Over the datasets where the fit converged and the parameter is free and "
            "determined; the others are counted, not averaged. SI units; sd: sample SD; "
            "cv: sd / mean.</p>",
            f'<div class="scroll">{to_html(population_table(cohort, model), table_id)}'
            "</div></section>",
        ]
    parts += [_provenance_section(cohort), "</body></html>", ""]
    return "\n".join(parts)


def _datasets_section(cohort) -> str:
    items = "".join(
        f"<li><code>{_e(label)}</code>: {_e(cohort.sources.get(label, ''))}</li>"
        for label in cohort.labels
    )
    errors = ""
    if cohort.errors:
        rows = "".join(
            f"<li><code>{_e(e['dataset'])}</code> {_e(e['model'])} ({_e(e['stage'])}): "
            f"{_e(e['error'])}</li>"
            for e in cohort.errors
        )
        errors = f'<h3 class="warn">{len(cohort.errors)} failed (errors.csv)</h3><ul>{rows}</ul>'
    return (
        f'<section id="datasets"><h2>Datasets</h2><details><summary>{len(cohort.labels)} '
        f"datasets</summary><ul>{items}</ul></details>{errors}</section>"
    )


def _provenance_section(cohort) -> str:
    versions = {}
    for fits in cohort.results.values():
        for result in fits.values():
            versions = result.versions
            break
        if versions:
            break
    # Sorted: a result read back from fit.json (saved with sorted keys) and one just
    # computed must give the same page.
    pairs = [*cohort.options.items(), *sorted(versions.items())]
    return (
        '<section id="provenance"><h2>Options, seeds and versions</h2>'
        f"{facts_table((k, _e(v)) for k, v in pairs)}"
        "<p>Each fit's data hash, seed and versions are in its <code>fit.json</code>.</p>"
        "</section>"
    )


def write_cohort_report(cohort, folder) -> Path:
    """Write ``folder/report.html``, the cohort page of ``cohort``; returns its path."""
    return write_text(Path(folder) / "report.html", cohort_html(cohort))
