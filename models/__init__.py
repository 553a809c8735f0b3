"""Lumped-parameter models of the seated human and their frequency responses.

>>> from seatfit import models
>>> m = models.load("4dof")
>>> h = m.response(m.default_parameters(), [1.0, 5.0], "transmissibility")  # (2, 4)
"""

from seatfit.models._loader import available, load, parse
from seatfit.models._model import SEAT, Link, Model, Preset, Structure, parameter_unit
from seatfit.models._regions import BodyRegions, body_regions
from seatfit.models._response import (
    KINDS,
    apparent_mass,
    dynamic_system,
    impedance,
    part_transmissibility,
    response_function,
    transmissibility,
)
from seatfit.models._solve import solve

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
    "dynamic_system",
    "impedance",
    "load",
    "parameter_unit",
    "parse",
    "part_transmissibility",
    "response_function",
    "solve",
    "transmissibility",
]
