"""The settings of the Levenberg-Marquardt engine (``_levenberg_marquardt.py``)."""

from __future__ import annotations

from dataclasses import dataclass

from seatfit._errors import FitError
from seatfit.fitting._lm_rules import DAMPING_RULES, DESCENTS

DAMPING_UPDATES = tuple(DAMPING_RULES)
ACCELERATIONS = tuple(DESCENTS)
JACOBIANS = ("forward", "reverse")


@dataclass(frozen=True)
class LMOptions:
    """Settings of the Levenberg-Marquardt engine (tolerances also go to other methods).

    max_iterations:
        Most trial steps per start, accepted or not (restarts and refinement steps
        included). ``scipy`` gets it as its limit on evaluations, ``lmfit`` ``n_free + 1``
        times it as its ``max_nfev``.
    ftol:
        Stop when both the actual and the predicted relative reduction of the sum of
        squares in a step are at most ``ftol`` (MINPACK's ftol).
    xtol:
        Stop when the step of every free parameter is at most ``xtol`` relative to
        its value (``|h_i| <= xtol (|u_i| + xtol)``; ``|h_i| <= xtol`` for log
        coordinates).
    gtol:
        Stop when the largest cosine between the residual and a Jacobian column is at
        most ``gtol`` (MINPACK's gtol).
    damping_update:
        ``"trust-region"`` (default, Moré 1978 as in MINPACK ``lmder``); ``"nielsen"``:
        on success ``lam *= max(1/3, 1 - (2 rho - 1)^3)`` and ``nu = 2``, on failure
        ``lam *= nu`` and ``nu *= 2`` (Nielsen 1999); ``"marquardt"``: ``lam /= 10`` on
        success, ``lam *= 10`` on failure.
    initial_radius:
        Trust-region radius at the start, as a factor of ``||D u0||`` (MINPACK's
        ``factor``; 1 rather than MINPACK's 100, which lets the first steps run off to
        far-away plateaus, e.g. NIST BoxBOD from start 1).
    initial_damping:
        Initial ``lam`` for ``"nielsen"`` and ``"marquardt"``, relative to the largest
        diagonal entry of ``(J D^-1)^T (J D^-1)`` (1 unless a column is zero).
    max_damping:
        ``lam`` above this (same relative units) means no step can reduce the cost:
        the run stops with ``NO_PROGRESS``.
    restarts:
        Restarts with fresh scaling after apparent convergence (see the module).
    refine_steps:
        Most Gauss-Newton refinement steps after convergence (see the module).
    acceleration:
        ``"none"`` (default) or ``"geodesic"`` (geodesic acceleration).
    acceleration_ratio:
        Largest accepted ``||D a|| / ||D v||`` with ``"geodesic"``.
    jacobian:
        ``"forward"`` (``jax.jacfwd``, default: one JVP per free parameter, best when
        ``n_free`` is smaller than the number of residuals) or ``"reverse"``
        (``jax.jacrev``, one VJP per residual).
    lanes:
        Starts run side by side in the compiled loop (``_lm_lanes.py``); results
        depend on it only through rounding. A wider batch costs less per lane and
        step, while its lanes idle longer behind the slowest starts; accelerators
        suit wider batches than a CPU. Other methods ignore it.
    """

    max_iterations: int = 2000
    ftol: float = 1e-15
    xtol: float = 1e-12
    gtol: float = 1e-15
    damping_update: str = "trust-region"
    initial_radius: float = 1.0
    initial_damping: float = 1e-3
    max_damping: float = 1e32
    restarts: int = 2
    refine_steps: int = 25
    acceleration: str = "none"
    acceleration_ratio: float = 0.75
    jacobian: str = "forward"
    lanes: int = 8

    def __post_init__(self):
        where = "LMOptions"
        for name, least in (
            ("max_iterations", 1),
            ("restarts", 0),
            ("refine_steps", 0),
            ("lanes", 1),
        ):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < least:
                raise FitError(f"{name} must be an integer >= {least}, got {value!r}", where=where)
        for name in ("ftol", "xtol", "gtol"):
            value = getattr(self, name)
            if not (0 <= value < 1):
                raise FitError(f"{name} must be in [0, 1), got {value!r}", where=where)
        for name in ("initial_radius", "initial_damping", "max_damping", "acceleration_ratio"):
            value = getattr(self, name)
            if not (0 < value < float("inf")):
                raise FitError(f"{name} must be a positive number, got {value!r}", where=where)
        for name, choices in (
            ("damping_update", DAMPING_UPDATES),
            ("acceleration", ACCELERATIONS),
            ("jacobian", JACOBIANS),
        ):
            if getattr(self, name) not in choices:
                raise FitError(
                    f"{name} must be one of {', '.join(choices)}, got {getattr(self, name)!r}",
                    where=where,
                )
