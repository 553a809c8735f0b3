"""Figure objects without pyplot state, and their atomic saving.

Figures are plain :class:`matplotlib.figure.Figure` objects (rendered by Agg), so a
notebook user gets the figure back instead of a global pyplot side effect.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.figure import Figure

from seatfit._errors import SeatfitError
from seatfit._io import atomic_path


def new_figure(width_in: float, height_in: float) -> Figure:
    """An empty figure of ``width_in`` x ``height_in`` inches, constrained layout."""
    return Figure(figsize=(width_in, height_in), layout="constrained")


def save_figure(figure: Figure, path: str | Path, dpi: int = 150) -> Path:
    """Save ``figure`` atomically; the format follows the suffix of ``path``."""
    path = Path(path)
    formats = figure.canvas.get_supported_filetypes()
    suffix = path.suffix.lstrip(".").lower()
    if suffix not in formats:
        raise SeatfitError(
            f"cannot tell the figure format from the name '{path.name}'",
            where=str(path),
            fix=f"end the name with one of: {', '.join('.' + s for s in sorted(formats))}",
        )
    try:
        with atomic_path(path) as tmp:
            figure.savefig(tmp, dpi=dpi)
    except OSError as exc:
        raise SeatfitError(
            f"cannot write the figure ({exc.strerror or exc})", where=str(path)
        ) from None
    return path
