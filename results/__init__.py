"""What a fit and a ranking produce, as data: numpy and the standard library only.

``seatfit.fitting`` makes these objects and ``seatfit.reports`` renders them, so that
reading and rendering saved results needs neither the engine nor JAX.

>>> from seatfit.results import FitResult, Ranking
>>> result = FitResult.load("out/4dof/fit.json")   # schema in ``_result_json.py``
>>> ranking = Ranking.load("out")                  # ranking.json and every fit.json
"""

from seatfit.results._identifiability import (
    LOG_STDERR_LIMIT,
    SPAN_FACTOR,
    Direction,
    Identifiability,
)
from seatfit.results._metrics import (
    GoodnessOfFit,
    InformationCriteria,
    goodness_of_fit,
    information_criteria,
)
from seatfit.results._ranking import COLUMNS, SEPARATION_DELTA_AICC, Ranking
from seatfit.results._result import Bootstrap, Curve, Estimate, FitResult, Multistart
from seatfit.results._result_json import decode_float, json_ready, read_schema_json
from seatfit.results._status import (
    CONVERGED,
    FTOL,
    GTOL,
    MAX_ITERATIONS,
    NO_PROGRESS,
    NOT_FINITE,
    RUNNING,
    STATUS_MESSAGES,
    XTOL,
    status_message,
)

__all__ = [
    "COLUMNS",
    "CONVERGED",
    "FTOL",
    "GTOL",
    "LOG_STDERR_LIMIT",
    "MAX_ITERATIONS",
    "NOT_FINITE",
    "NO_PROGRESS",
    "RUNNING",
    "SEPARATION_DELTA_AICC",
    "SPAN_FACTOR",
    "STATUS_MESSAGES",
    "XTOL",
    "Bootstrap",
    "Curve",
    "Direction",
    "Estimate",
    "FitResult",
    "GoodnessOfFit",
    "Identifiability",
    "InformationCriteria",
    "Multistart",
    "Ranking",
    "decode_float",
    "goodness_of_fit",
    "information_criteria",
    "json_ready",
    "read_schema_json",
    "status_message",
]
