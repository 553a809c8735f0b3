"""Figures of a cohort: every dataset with its best fit, and parameter distributions."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from seatfit.reports._figure import new_figure
from seatfit.reports._model_figures import FREQUENCY_LABEL
from seatfit.reports._palette import model_color

#: Most panels in the small multiples (a 200-dataset cohort would need a poster).
MAX_PANELS = 48
PANEL_COLUMNS = 6


def best_model(fits: dict) -> str | None:
    """The model with the lowest AICc among ``{model: FitResult}`` (None if empty)."""
    finite = {m: r.criteria.aicc for m, r in fits.items() if math.isfinite(r.criteria.aicc)}
    return min(finite, key=finite.get) if finite else next(iter(fits), None)


def small_multiples_figure(cohort) -> Figure:
    """One panel per dataset (the first :data:`MAX_PANELS`): the first fitted curve's
    data (with +/- 1 SD where given) and the curve of the model ranked first by AICc."""
    labels = [label for label, fits in cohort.results.items() if fits][:MAX_PANELS]
    columns = min(PANEL_COLUMNS, max(len(labels), 1))
    rows = max(math.ceil(len(labels) / columns), 1)
    figure = new_figure(2.3 * columns, 1.9 * rows + 0.3)
    axes = figure.subplots(rows, columns, squeeze=False, sharex=True)
    for ax in axes.flat[len(labels) :]:
        ax.set_visible(False)
    for ax, label in zip(axes.flat, labels, strict=False):
        fits = cohort.results[label]
        name = best_model(fits)
        result = fits[name]
        curve = result.curves[0]
        f = np.asarray(result.frequency_hz)
        if curve.std is not None:
            ax.fill_between(f, curve.data - curve.std, curve.data + curve.std, color="0.85")
        ax.plot(f, curve.data, "k.", markersize=1.5)
        ax.plot(f, curve.model, color=model_color(name), linewidth=1.4)
        ax.set_title(f"{label}: {name}", fontsize=7.5)
        ax.tick_params(labelsize=6.5)
        ax.grid(True, alpha=0.3)
    for ax in axes[-1]:
        ax.set_xlabel(FREQUENCY_LABEL, fontsize=7)
    return figure


def distribution_figure(cohort, model) -> Figure:
    """Strip and box plot of every free parameter of ``model`` over the datasets where
    it is determined, each divided by its median (log axis), so that masses,
    stiffnesses and dampers share one axis."""
    names, samples = [], []
    for name in model.parameter_names:
        values = [
            fits[model.name].parameters[name].value
            for fits in cohort.results.values()
            if model.name in fits
            and fits[model.name].success
            and fits[model.name].parameters[name].vary
            and not fits[model.name].parameters[name].flagged
        ]
        if values:
            names.append(name)
            samples.append(np.asarray(values) / np.median(values))
    figure = new_figure(max(4.0, 0.55 * len(names) + 1.5), 3.4)
    ax = figure.subplots()
    color = model_color(model.name)
    if samples:
        ax.boxplot(samples, widths=0.55, showfliers=False, medianprops={"color": color})
        for i, values in enumerate(samples, start=1):
            offsets = np.linspace(-0.18, 0.18, values.size) if values.size > 1 else [0.0]
            ax.plot(i + np.asarray(offsets), values, ".", color=color, alpha=0.7, markersize=4)
        ax.set_yscale("log")
        ax.set_xticks(range(1, len(names) + 1), names, rotation=60, ha="right", fontsize=7)
    else:
        ax.text(0.5, 0.5, "no determined parameter", ha="center", transform=ax.transAxes)
    ax.set_ylabel("value / cohort median (-)")
    ax.set_title(f"{model.name}: determined parameters over the cohort", fontsize=9)
    ax.grid(True, axis="y", alpha=0.3)
    return figure
