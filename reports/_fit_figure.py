"""The figure of one fit: data with its spread, the fitted model, and the residuals."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from seatfit.reports._figure import new_figure
from seatfit.reports._model_figures import FREQUENCY_LABEL
from seatfit.reports._palette import model_color


def fit_figure(result, color: str | None = None) -> Figure:
    """One column per fitted response: curve panel above, weighted-residual panel below.

    ``result`` is a :class:`seatfit.fitting.FitResult`; the data spread is +/- 1 std
    where the data give one. Residuals are (model - data) / std (or model - data).
    ``color`` defaults to the model's colour (:func:`~seatfit.reports.model_color`).
    """
    color = color or model_color(result.model)
    curves = result.curves
    f = np.asarray(result.frequency_hz)
    figure = new_figure(4.6 * len(curves), 5.0)
    axes = figure.subplots(
        2, len(curves), squeeze=False, sharex="col", gridspec_kw={"height_ratios": [3, 1]}
    )
    for column, curve in enumerate(curves):
        top, bottom = axes[0, column], axes[1, column]
        if curve.std is not None:
            top.fill_between(
                f,
                curve.data - curve.std,
                curve.data + curve.std,
                color="0.8",
                label="data +/- 1 SD",
            )
        top.plot(f, curve.data, "k.", markersize=3, label="data")
        top.plot(f, curve.model, color=color, linewidth=1.8, label=f"{result.model} fit")
        top.set_ylabel(f"{curve.key} ({curve.unit})" if curve.unit else curve.key)
        top.set_title(f"{result.model} on {result.dataset['name']}: {curve.key}", fontsize=9)
        top.grid(True, alpha=0.3)
        top.legend(fontsize=7.5, frameon=False)
        residual = (curve.model - curve.data) * curve.weight
        bottom.axhline(0.0, color="0.5", linewidth=0.8)
        bottom.plot(f, residual, ".", color=color, markersize=3)
        bottom.set_xlabel(FREQUENCY_LABEL)
        bottom.set_ylabel(
            "weighted residual (-)" if curve.std is not None else f"residual ({curve.unit or '-'})"
        )
        bottom.grid(True, alpha=0.3)
    return figure
