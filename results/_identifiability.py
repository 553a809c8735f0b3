"""What the data determine, as saved with a fit: the singular-value summary of the
scaled Jacobian at the optimum (computed by ``seatfit.fitting``).

Directions and standard errors are in internal coordinates (log-parameters for
positive physical quantities), so that a unit step is the same relative change for
every parameter.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

#: A direction whose 95 % interval spans more than this factor is "undetermined".
SPAN_FACTOR = 10.0
#: Standard error in log units at which a 95 % interval spans SPAN_FACTOR.
LOG_STDERR_LIMIT = math.log(SPAN_FACTOR) / (2 * 1.959963984540054)


@dataclass(frozen=True)
class Direction:
    """A poorly determined combination of parameters (a right singular vector)."""

    singular_value: float
    log_stderr: float
    components: dict[str, float]
    description: str


@dataclass(frozen=True)
class Identifiability:
    """Singular-value summary of the scaled Jacobian.

    ``rank`` counts directions determined to better than a factor
    :data:`SPAN_FACTOR` (95 %); ``numerical_rank`` those not numerically zero;
    ``undetermined`` names the rest in words; ``flagged`` lists parameters whose own
    95 % interval spans more than a factor :data:`SPAN_FACTOR`.
    """

    free_parameters: int
    rank: int
    numerical_rank: int
    condition_number: float
    singular_values: tuple[float, ...]
    undetermined: tuple[Direction, ...]
    flagged: tuple[str, ...]

    @property
    def summary(self) -> str:
        """E.g. ``"6/8 directions determined, 5/8 parameters; cond 3.2e+05"``."""
        n = self.free_parameters
        return (
            f"{self.rank}/{n} directions determined, {n - len(self.flagged)}/{n} parameters; "
            f"cond {self.condition_number:.2g}"
        )

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> Identifiability:
        data = dict(data)
        data["singular_values"] = tuple(data["singular_values"])
        data["undetermined"] = tuple(Direction(**d) for d in data["undetermined"])
        data["flagged"] = tuple(data["flagged"])
        return cls(**data)
