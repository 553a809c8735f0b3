"""Status codes of a least-squares run, shared by every method.

A run of any method (``lm``, ``secant``, ``lmfit``, ``scipy``, ``de``) ends with one of these
integer codes; :data:`CONVERGED` lists the ones that count as success.
"""

from __future__ import annotations

__all__ = [
    "CONVERGED",
    "FTOL",
    "GTOL",
    "MAX_ITERATIONS",
    "NOT_FINITE",
    "NO_PROGRESS",
    "RUNNING",
    "STATUS_MESSAGES",
    "XTOL",
    "status_message",
]

RUNNING = 0
FTOL = 1
XTOL = 2
GTOL = 3
MAX_ITERATIONS = 4
NOT_FINITE = 5
NO_PROGRESS = 6

CONVERGED = (FTOL, XTOL, GTOL)

STATUS_MESSAGES = {
    RUNNING: "still running (not a final status)",
    FTOL: "converged: the relative reduction of the sum of squares is below ftol",
    XTOL: "converged: the relative size of the step is below xtol",
    GTOL: "converged: the residual is orthogonal to the Jacobian columns within gtol",
    MAX_ITERATIONS: "stopped: the maximum number of iterations was reached",
    NOT_FINITE: "failed: the residual or its Jacobian is not finite at the start point",
    NO_PROGRESS: (
        "stopped: no step reduces the sum of squares "
        "(LM damping at its upper limit, or trust radius below xtol)"
    ),
}


def status_message(status: int) -> str:
    """The readable message of one status code."""
    return STATUS_MESSAGES.get(int(status), f"unknown status {int(status)}")
