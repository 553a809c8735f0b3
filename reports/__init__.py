"""Figures and tables of seatfit results (matplotlib ``Figure`` objects, no pyplot state)."""

from seatfit.reports._figure import new_figure, save_figure
from seatfit.reports._model_figures import seat_to_head_figure, segment_transmissibility_figure
from seatfit.reports._schematic import schematic_figure, schematic_layout

__all__ = [
    "new_figure",
    "save_figure",
    "schematic_figure",
    "schematic_layout",
    "seat_to_head_figure",
    "segment_transmissibility_figure",
]
