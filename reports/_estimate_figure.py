"""The figure of curves estimated from recordings: modulus, phase and coherence.

One column per curve (``stht``, ``tr_<part>``, ``apparent_mass``), three rows: the
modulus with its ±1.96 SD band (the random error of a single recording's estimate, or
the spread between recordings of a mean), the phase in degrees (unwrapped), and the
coherence g² of every recording that went into it (kept by
:func:`~seatfit.datasets.estimate` in ``metadata.extra["estimate"]``), with the
``coherence_min`` threshold dashed where one was set.
"""

from __future__ import annotations

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import to_hex
from matplotlib.figure import Figure

from seatfit.reports._figure import new_figure
from seatfit.reports._model_figures import FREQUENCY_LABEL

#: Normal quantile of the shaded band: 95 % of a well-calibrated estimate's points.
BAND_Z = 1.96


def _coherences(dataset) -> dict[str, dict[str, np.ndarray]]:
    """``{recording name: {key: coherence (F,)}}`` of a single or combined estimate."""
    record = dataset.metadata.extra.get("estimate", {}).get("coherence", {})
    if record and all(isinstance(v, list) for v in record.values()):
        record = {dataset.name: record}
    return {
        name: {k: np.asarray(v, float) for k, v in curves.items()}
        for name, curves in record.items()
    }


def estimate_figure(datasets) -> Figure:
    """Modulus, phase and coherence against frequency, per curve, of one or several
    estimated datasets (drawn over each other, one colour each)."""
    datasets = list(datasets)
    keys = list(dict.fromkeys(k for d in datasets for k in d.keys()))
    colors = [to_hex(c) for c in colormaps["viridis"](np.linspace(0.0, 0.85, len(datasets)))]
    if len(datasets) == 1:
        colors = ["k"]
    figure = new_figure(3.4 * len(keys) + 0.6, 7.2)
    axes = figure.subplots(3, len(keys), squeeze=False, sharex=True)
    for dataset, color in zip(datasets, colors, strict=True):
        f = dataset.frequency_hz
        coherence = _coherences(dataset)
        for j, key in enumerate(keys):
            if key not in dataset.keys():
                continue
            r = dataset.response(key)
            ax = axes[0, j]
            if r.std is not None:
                ax.fill_between(
                    f,
                    r.modulus - BAND_Z * r.std,
                    r.modulus + BAND_Z * r.std,
                    color=color,
                    alpha=0.18,
                    linewidth=0,
                )
            ax.plot(f, r.modulus, color=color, linewidth=1.2, label=dataset.name)
            if r.phase_deg is not None:
                axes[1, j].plot(f, np.unwrap(r.phase_deg, period=360.0), color=color)
            for curves in coherence.values():
                if key in curves and curves[key].size == f.size:
                    axes[2, j].plot(f, curves[key], color=color, linewidth=0.9)
    threshold = max(
        (d.metadata.extra.get("estimate", {}).get("coherence_min", 0.0) for d in datasets),
        default=0.0,
    )
    for j, key in enumerate(keys):
        unit = "kg" if key == "apparent_mass" else "-"
        what = "|Z_head / Z_seat|" if key == "stht" else f"|{key}|"
        axes[0, j].set_ylabel(f"{what} ({unit})")
        axes[0, j].set_title(key, fontsize=9)
        axes[0, j].set_ylim(bottom=0)
        axes[1, j].set_ylabel("phase (deg)")
        axes[2, j].set_ylabel("coherence g² (-)")
        axes[2, j].set_ylim(0, 1.02)
        if threshold > 0:
            axes[2, j].axhline(threshold, color="0.4", linestyle="--", linewidth=0.8)
        axes[2, j].set_xlabel(FREQUENCY_LABEL)
        for ax in axes[:, j]:
            ax.grid(True, alpha=0.3)
    if len(datasets) <= 8:
        axes[0, 0].legend(fontsize=7, frameon=False)
    figure.suptitle(f"Estimated curves (shaded: ±{BAND_Z} SD), phase and coherence", fontsize=10)
    return figure
