"""Figure objects without pyplot state, and their atomic saving.

Figures are plain :class:`matplotlib.figure.Figure` objects (rendered by Agg), so a
notebook user gets the figure back instead of a global pyplot side effect.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.backend_bases import FigureCanvasBase
from matplotlib.figure import Figure

from seatfit._errors import SeatfitError
from seatfit._io import atomic_path, output_file


def new_figure(width_in: float, height_in: float) -> Figure:
    """An empty figure of ``width_in`` x ``height_in`` inches, constrained layout."""
    return Figure(figsize=(width_in, height_in), layout="constrained")


def figure_path(path: str | Path) -> Path:
    """``path`` as the name of a figure file: its suffix must name a format that
    matplotlib writes (``.png``, ``.svg``, ``.pdf``...), else one line says which; and
    it must be a file that can be written there (:func:`seatfit._io.output_file`). The
    commands call it before their work, so that a bad name is refused at once."""
    path = output_file(path)
    formats = FigureCanvasBase.get_supported_filetypes()
    if path.suffix.lstrip(".").lower() not in formats:
        raise SeatfitError(
            f"cannot tell the figure format from the name '{path.name}'",
            where=str(path),
            fix=f"end the name with one of: {', '.join('.' + s for s in sorted(formats))}",
        )
    return path


def save_figure(figure: Figure, path: str | Path, dpi: int = 150) -> Path:
    """Save ``figure`` atomically; the format follows the suffix of ``path``
    (:func:`figure_path`)."""
    path = figure_path(path)
    try:
        with atomic_path(path) as tmp:
            figure.savefig(tmp, dpi=dpi)
    except OSError as exc:
        raise SeatfitError(
            f"cannot write the figure ({exc.strerror or exc})", where=str(path)
        ) from None
    return path
