"""Frequency-response figures of models: per-segment and seat-to-head comparisons."""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.figure import Figure

from seatfit.models import Model
from seatfit.reports._figure import new_figure

MODULUS_LABEL = "transmissibility |Z_i / Z_seat| (-)"
FREQUENCY_LABEL = "frequency (Hz)"


def segment_transmissibility_figure(
    model: Model, frequency_hz, transmissibility, title: str | None = None, colors=None
) -> Figure:
    """Modulus of every segment's transmissibility against frequency, one line each.

    ``frequency_hz`` (F,) in Hz; ``transmissibility`` (F, n) complex or modulus, columns
    in ``model.segments`` order (as ``model.response(..., "transmissibility")``). The
    seat-to-head curve is drawn thicker. ``colors``: one per segment (default: the
    colour cycle).
    """
    f = np.asarray(frequency_hz, dtype=float)
    modulus = np.abs(np.asarray(transmissibility))
    if modulus.shape != (f.size, model.dof):
        raise ValueError(
            f"transmissibility must have shape ({f.size}, {model.dof}), got {modulus.shape}"
        )
    figure = new_figure(6.4, 4.2)
    ax = figure.add_subplot()
    for i, segment in enumerate(model.segments):
        head = segment == "head"
        ax.plot(
            f,
            modulus[:, i],
            label=segment.replace("_", " "),
            color=None if colors is None else colors[i],
            linewidth=2.4 if head else 1.3,
            zorder=3 if head else 2,
        )
    ax.axhline(1.0, color="0.6", linewidth=0.8, linestyle=":")
    ax.set_xlim(f[0], f[-1])
    ax.set_ylim(bottom=0)
    ax.set_xlabel(FREQUENCY_LABEL)
    ax.set_ylabel(MODULUS_LABEL)
    ax.set_title(title or f"{model.title}: segment transmissibility", fontsize=9, wrap=True)
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7.5, ncol=2 if model.dof > 6 else 1, frameon=False)
    return figure


def seat_to_head_figure(curves: Mapping[str, tuple], title: str | None = None) -> Figure:
    """Seat-to-head transmissibility modulus of several models on one axis.

    ``curves`` maps a legend label to ``(frequency_hz (F,), head transmissibility (F,))``,
    the latter complex or modulus.
    """
    figure = new_figure(6.4, 4.2)
    ax = figure.add_subplot()
    lows, highs = [], []
    for label, (frequency_hz, head) in curves.items():
        f = np.asarray(frequency_hz, dtype=float)
        ax.plot(f, np.abs(np.asarray(head)), label=label, linewidth=1.6)
        lows.append(f.min())
        highs.append(f.max())
    ax.axhline(1.0, color="0.6", linewidth=0.8, linestyle=":")
    if curves:
        ax.set_xlim(min(lows), max(highs))
        ax.legend(fontsize=8, frameon=False)
    ax.set_ylim(bottom=0)
    ax.set_xlabel(FREQUENCY_LABEL)
    ax.set_ylabel("seat-to-head transmissibility |Z_head / Z_seat| (-)")
    ax.set_title(title or "Seat-to-head transmissibility", fontsize=9)
    ax.grid(True, alpha=0.3)
    return figure
