"""Figures of a model ranking: the stacked comparison and each model's diagnostics.

Every figure is a :class:`matplotlib.figure.Figure` (no pyplot state) drawn from saved
results only (a :class:`~seatfit.fitting.FitResult` or a ranking), so a report can be
regenerated without refitting. A model has the same colour everywhere
(:func:`~seatfit.reports.model_color`); data are black, their spread grey.
"""

from __future__ import annotations

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import to_hex
from matplotlib.figure import Figure
from matplotlib.ticker import LogFormatter, MaxNLocator, NullLocator

from seatfit import models
from seatfit.reports._figure import new_figure
from seatfit.reports._fit_figure import fit_figure
from seatfit.reports._model_figures import FREQUENCY_LABEL, segment_transmissibility_figure
from seatfit.reports._palette import model_color
from seatfit.reports._schematic import schematic_figure
from seatfit.results import CONVERGED

#: Points of the frequency grid the fitted segment curves are drawn on (smooth lines).
CURVE_POINTS = 300
#: Response keys of the seat-to-head curve, in order of preference.
HEAD_KEYS = ("stht", "tr_head")


def result_model(result) -> models.Model:
    """The model a result was fitted with: bundled by name, else its saved file path."""
    if result.model in models.available():
        return models.load(result.model)
    return models.load(result.model_path)


def unit_label(unit: str) -> str:
    """``-`` for a dimensionless quantity, else the unit."""
    return "-" if unit in ("", "dimensionless", "-") else unit


def _head_curve(result):
    """The seat-to-head curve of a result if it was fitted, else its first curve."""
    by_key = {c.key: c for c in result.curves}
    return next((by_key[k] for k in HEAD_KEYS if k in by_key), result.curves[0])


def comparison_figure(ranking, title: str | None = None, curve_label: str = "fit") -> Figure:
    """One panel per model, stacked: the data with its spread and the fitted curve.

    As the source study's comparison figure, for the seat-to-head curve (or, when it
    was not fitted, each model's first fitted response). Models by number of degrees
    of freedom; each panel states the model's rank, fit % and AICc. Also draws an
    :class:`~seatfit.fitting.Evaluation` (given parameter sets, ``curve_label``
    "model"), whose rows are coloured by their model (``model_name``).
    """
    rows = {r["model"]: r for r in ranking.rows}
    results = sorted(ranking.results.values(), key=lambda r: (r.dof, r.model))
    figure = new_figure(7.0, 1.9 * len(results) + 0.9)
    axes = figure.subplots(len(results), 1, squeeze=False, sharex=True, sharey=True)[:, 0]
    for ax, result in zip(axes, results, strict=True):
        curve = _head_curve(result)
        f = np.asarray(result.frequency_hz)
        if curve.std is not None:
            ax.fill_between(
                f, curve.data - curve.std, curve.data + curve.std, color="0.82", label="data ± 1 SD"
            )
        ax.plot(f, curve.data, "k.", markersize=3, label="data")
        color = model_color(getattr(result, "model_name", result.model))
        ax.plot(f, curve.model, color=color, linewidth=2.0, label=curve_label)
        row = rows[result.model]
        ax.text(
            0.99,
            0.93,
            f"{result.model} ({result.dof} DOF): rank {row['rank']}, "
            f"fit {row['fit_percent']:.1f} %, AICc {row['aicc']:.1f}",
            transform=ax.transAxes,
            ha="right",
            va="top",
            fontsize=8.5,
            color=color,
        )
        what = "|Z_head / Z_seat|" if curve.key in HEAD_KEYS else f"|{curve.key}|"
        ax.set_ylabel(f"{what} ({unit_label(curve.unit)})")
        ax.grid(True, alpha=0.3)
    # Once all panels are drawn: the shared axis then spans every curve (a limit set
    # on the first panel would freeze its top for the others).
    axes[0].set_ylim(bottom=0)
    axes[0].legend(fontsize=7.5, frameon=False, loc="upper left")
    axes[-1].set_xlabel(FREQUENCY_LABEL)
    axes[-1].set_xlim(
        float(np.min(results[0].frequency_hz)), float(np.max(results[0].frequency_hz))
    )
    title = title or f"Fitted models on '{ranking.dataset.get('name', '')}' (one panel per model)"
    figure.suptitle(title, fontsize=10)
    return figure


def segments_figure(result, model: models.Model | None = None) -> Figure:
    """Every segment's transmissibility at the fitted values, with the fitted data.

    Curves on :data:`CURVE_POINTS` frequencies across the fitted band: the head in the
    model's colour, the other segments on the cividis scale in segment order (no
    other model's colour); the observed transmissibility curves of the fit are drawn
    as dots in their segment's colour.
    """
    model = model or result_model(result)
    f_fit = np.asarray(result.frequency_hz)
    f = np.linspace(f_fit.min(), f_fit.max(), CURVE_POINTS)
    h = models.dense_transmissibility(model, result.values, f)
    shades = colormaps["cividis"](np.linspace(0.0, 0.85, model.dof))
    colors = [
        model_color(result.model) if s == "head" else to_hex(shades[i])
        for i, s in enumerate(model.segments)
    ]
    figure = segment_transmissibility_figure(
        model,
        f,
        h,
        title=f"{model.title}\n(fitted to '{result.dataset.get('name', '')}')",
        colors=colors,
    )
    ax = figure.axes[0]
    for curve in result.curves:
        segment = "head" if curve.key in HEAD_KEYS else curve.key.removeprefix("tr_")
        if curve.key.startswith(("stht", "tr_")) and segment in model.segments:
            color = colors[model.segments.index(segment)]
            ax.plot(f_fit, curve.data, ".", color=color, markersize=3, alpha=0.7)
    return figure


def correlation_figure(result) -> Figure:
    """Correlation matrix of the free parameters as a heat map (-1 blue to +1 red).

    Correlations are those of the internal (log) coordinates at the optimum; entries
    that are not finite (a parameter along an undetermined direction) are grey.
    """
    names = result.free_names
    n = len(names)
    corr = np.ma.masked_invalid(np.asarray(result.correlation, dtype=float))
    size = min(max(3.8, 0.2 * n + 2.4), 9.5)
    figure = new_figure(size + 0.9, size)
    ax = figure.add_subplot()
    cmap = colormaps["RdBu_r"].with_extremes(bad="0.7")
    image = ax.imshow(corr, cmap=cmap, vmin=-1.0, vmax=1.0, interpolation="nearest")
    fontsize = 7.5 if n <= 12 else max(4.5, 8.5 - n / 8)
    ax.set_xticks(range(n), names, rotation=90, fontsize=fontsize)
    ax.set_yticks(range(n), names, fontsize=fontsize)
    ax.set_xlabel("free parameter (log coordinate)")
    ax.set_ylabel("free parameter (log coordinate)")
    ax.set_title(
        f"{result.model}: parameter correlations"
        + (" (grey: undetermined)" if np.ma.is_masked(corr) else ""),
        fontsize=9,
    )
    bar = figure.colorbar(image, ax=ax, shrink=0.8)
    bar.set_label("correlation coefficient (-)")
    return figure


def multistart_figure(result) -> Figure:
    """Final cost of every start, sorted; the best marked; the share that reached it.

    Filled markers are starts that converged, hollow ones stopped for another reason
    (iteration limit, no progress); starts that failed (non-finite cost) are counted
    in the title.
    """
    m = result.multistart
    cost = np.asarray(m.cost, dtype=float)
    status = np.asarray(m.status)
    finite = np.isfinite(cost)
    order = np.argsort(np.where(finite, cost, np.inf), kind="stable")[: int(finite.sum())]
    color = model_color(result.model)
    figure = new_figure(5.6, 3.6)
    ax = figure.add_subplot()
    x = np.arange(1, order.size + 1)
    converged = np.isin(status[order], CONVERGED)
    ax.plot(x[converged], cost[order][converged], "o", color=color, markersize=4, label="converged")
    ax.plot(
        x[~converged],
        cost[order][~converged],
        "o",
        markerfacecolor="none",
        color=color,
        markersize=4,
        label="stopped",
    )
    best = float(cost[m.best_index])
    ax.plot([1], [best], "*", color="k", markersize=12, label=f"best (start {m.best_index})")
    ax.axhline(best * (1 + m.rtol), color="0.5", linewidth=0.8, linestyle=":")
    shown = cost[order]
    # A log axis only where the costs span decades (else it just distorts the ticks),
    # labelled at the decades in plain numbers: minor ticks and mathtext labels (10^n)
    # were over a third of the time spent drawing this figure.
    if shown.size and np.all(shown > 0) and shown.max() > 10 * shown.min():
        ax.set_yscale("log")
        ax.yaxis.set_minor_locator(NullLocator())
        ax.yaxis.set_major_formatter(LogFormatter())
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    failed = int((~finite).sum())
    verdict = "confirmed" if m.confirmed else "NOT confirmed"
    ax.set_title(
        f"{result.model}: {m.confirmations} independent path(s) of {cost.size} runs reach "
        f"the best cost ({verdict})" + (f"; {failed} failed" if failed else ""),
        fontsize=9,
    )
    ax.set_xlabel("start, sorted by final cost (count)")
    ax.set_ylabel("final cost, weighted RSS (-)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7.5, frameon=False)
    return figure


#: Per-model figures of a report, in order: file-name kind and heading.
MODEL_FIGURES = (
    ("schematic", "Topology (assumed connectivity)"),
    ("segments", "Transmissibility of every segment"),
    ("residuals", "Fit and residuals"),
    ("correlation", "Correlation matrix"),
    ("multistart", "Multistart summary"),
)


def report_figures(ranking) -> dict[str, Figure]:
    """Every figure of a report by name: ``comparison``, then ``<model>_<kind>`` for
    each kind of :data:`MODEL_FIGURES`, models by rank."""
    figures = {"comparison": comparison_figure(ranking)}
    for row in sorted(ranking.rows, key=lambda r: r["rank"]):
        name, result = row["model"], ranking.results[row["model"]]
        model = result_model(result)
        figures[f"{name}_schematic"] = schematic_figure(model)
        figures[f"{name}_segments"] = segments_figure(result, model)
        figures[f"{name}_residuals"] = fit_figure(result)
        figures[f"{name}_correlation"] = correlation_figure(result)
        figures[f"{name}_multistart"] = multistart_figure(result)
    return figures
