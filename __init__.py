"""seatfit: identify lumped-parameter models of the seated human from vibration data.

Subpackages: :mod:`seatfit.models` (model descriptions and their JAX frequency
responses), :mod:`seatfit.datasets` (measured curves), :mod:`seatfit.fitting`
(least squares, uncertainty, ranking) and :mod:`seatfit.reports` (tables, figures,
HTML). Importing seatfit switches JAX to float64: every number seatfit computes is
double precision.
"""

import os
import sys

# float64 everywhere; JAX itself is imported only by the parts that compute, so that
# commands which only read files start fast. JAX reads this variable when imported.
if "jax" in sys.modules:
    sys.modules["jax"].config.update("jax_enable_x64", True)
else:
    os.environ["JAX_ENABLE_X64"] = "1"

from seatfit._errors import (  # noqa: E402
    DatasetError,
    FitError,
    ModelError,
    SeatfitError,
    SeatfitWarning,
)

__version__ = "0.1.0"

__all__ = [
    "DatasetError",
    "FitError",
    "ModelError",
    "SeatfitError",
    "SeatfitWarning",
    "__version__",
]
