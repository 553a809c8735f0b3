"""The folders a fit and a ranking leave on disk, written from their results.

A fit folder (:func:`write_fit`): ``fit.json``, ``parameters.csv``, ``fit.png`` and
``waterfall.png``. A ranking folder (:func:`write_ranking`): ``ranking.json`` and
``<model>/fit.json`` (:meth:`~seatfit.results.Ranking.save`), the report with its
tables and figures (:func:`~seatfit.reports.write_report`), and per model
``parameters.csv`` and ``fit.png``. Several rankings side by side get
``summary.csv`` and ``summary.md`` (:func:`write_summary`). Every file is written
atomically; nothing here fits, so the folders can be rewritten from saved results.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

from seatfit._io import csv_text, write_bytes, write_text
from seatfit.reports._figure import save_figure
from seatfit.reports._fit_figure import fit_figure
from seatfit.reports._html import write_report
from seatfit.reports._report_figures import multistart_figure
from seatfit.reports._tables import summary_csv, summary_markdown
from seatfit.results import Estimate


def parameters_csv(estimates) -> str:
    """``parameters.csv``: one row per :class:`~seatfit.results.Estimate`, its fields
    as columns (``name`` first), the text ``result.to_dataframe().to_csv(
    float_format="%.10g")`` writes: floats to 10 significant digits, a NaN as an empty
    cell, booleans as ``True``/``False``; without importing pandas, which nothing else
    of a ranking needs."""
    columns = [f.name for f in dataclasses.fields(Estimate)]

    def cell(value) -> str:
        if isinstance(value, float):
            return "" if math.isnan(value) else f"{value:.10g}"
        return str(value)

    return csv_text(columns, ([cell(getattr(e, c)) for c in columns] for e in estimates))


def write_fit(result, folder) -> Path:
    """``fit.json``, ``parameters.csv``, ``fit.png`` (:func:`fit_figure`) and
    ``waterfall.png`` (:func:`multistart_figure`) of ``result`` in ``folder``; returns
    the folder."""
    folder = Path(folder)
    result.save(folder / "fit.json")
    write_text(folder / "parameters.csv", parameters_csv(result.estimates))
    save_figure(fit_figure(result), folder / "fit.png")
    save_figure(multistart_figure(result), folder / "waterfall.png")
    return folder


def write_ranking(ranking, folder) -> Path:
    """Every file of a ranking in ``folder`` (see the module docstring); returns the
    report's path.

    Each model's ``fit.json`` is written once (by the ranking); its ``fit.png`` is the
    report's figure of that fit, copied, not drawn a second time.
    """
    folder = Path(folder)
    ranking.save(folder)
    report = write_report(folder)
    for name, result in ranking.results.items():
        write_text(folder / name / "parameters.csv", parameters_csv(result.estimates))
        residuals = folder / "figures" / f"{name}_residuals.png"
        write_bytes(folder / name / "fit.png", residuals.read_bytes())
    return report


def write_summary(folder, rankings: dict) -> list[Path]:
    """``summary.csv`` and ``summary.md`` in ``folder``: the rank of each model on each
    dataset, ``rankings`` by folder label (sorted, so that a rewrite gives the same
    bytes)."""
    folder = Path(folder)
    ordered = {label: rankings[label] for label in sorted(rankings)}
    return [
        write_text(folder / "summary.csv", summary_csv(ordered)),
        write_text(folder / "summary.md", summary_markdown(ordered)),
    ]
