"""seatfit: identify lumped-parameter models of the seated human from vibration data.

Subpackages: :mod:`seatfit.models` (model descriptions and their JAX frequency
responses), :mod:`seatfit.datasets` (measured curves), :mod:`seatfit.fitting`
(least squares, uncertainty, ranking) and :mod:`seatfit.reports` (tables, figures,
HTML). Importing seatfit switches JAX to float64: every number seatfit computes is
double precision.
"""

import jax

jax.config.update("jax_enable_x64", True)

from seatfit._errors import DatasetError, FitError, ModelError, SeatfitError  # noqa: E402

__version__ = "0.1.0"

__all__ = ["DatasetError", "FitError", "ModelError", "SeatfitError", "__version__"]
