"""One colour per model, the same in every figure and table of seatfit.

The bundled models have fixed colours; any other model (a user's ``.toml``) gets one
of the remaining colours chosen by a stable hash of its name, so it keeps its colour
from one run, report or process to the next.
"""

from __future__ import annotations

import zlib

#: Colours of the bundled models (matplotlib's tab10 blue, orange, green, red).
MODEL_COLORS = {
    "2dof": "#1f77b4",
    "4dof": "#ff7f0e",
    "7dof": "#2ca02c",
    "11dof": "#d62728",
}
#: Colours for other models (the rest of tab10, without grey, which marks data).
OTHER_COLORS = ("#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf")


def model_color(name: str) -> str:
    """The hex colour of model ``name`` (bundled name, or any other model's name)."""
    if name in MODEL_COLORS:
        return MODEL_COLORS[name]
    return OTHER_COLORS[zlib.crc32(name.encode("utf-8")) % len(OTHER_COLORS)]
