"""Lumped-parameter models of the seated human and their frequency responses.

>>> from seatfit import models
>>> m = models.load("4dof")
>>> h = m.response(m.default_parameters(), [1.0, 5.0], "transmissibility")  # (2, 4)
>>> curves = models.curves_of(m, m.default_parameters(), [1.0, 5.0], ["stht", "apparent_mass"])
"""

import importlib

from seatfit.models._curves import curves_of, dense_transmissibility, response_curves
from seatfit.models._keys import kind_of, response_key
from seatfit.models._loader import available, load, parse
from seatfit.models._model import KINDS, SEAT, Link, Model, Preset, Structure, parameter_unit
from seatfit.models._regions import BodyRegions, body_regions

#: The names whose modules import JAX, by module: loaded on first use, so that reading
#: and drawing models (``seatfit.reports``) does not start JAX.
_JAX_NAMES = {
    "apparent_mass": "_response",
    "impedance": "_response",
    "part_transmissibility": "_response",
    "response_function": "_response",
    "transmissibility": "_response",
}


def __getattr__(name: str):
    if name in _JAX_NAMES:
        value = getattr(importlib.import_module(f"{__name__}.{_JAX_NAMES[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = [
    "KINDS",
    "SEAT",
    "Link",
    "Model",
    "Preset",
    "Structure",
    "BodyRegions",
    "apparent_mass",
    "body_regions",
    "available",
    "curves_of",
    "dense_transmissibility",
    "impedance",
    "kind_of",
    "load",
    "parameter_unit",
    "parse",
    "part_transmissibility",
    "response_curves",
    "response_function",
    "response_key",
    "transmissibility",
]
