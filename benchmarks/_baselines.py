"""The baselines: the same response in plain numpy, fitted by lmfit and by SciPy.

Both baselines compute the transmissibility with
:func:`seatfit.models.dense_transmissibility` (one batched ``np.linalg.solve`` over all
frequencies, no JAX). Both fit the benchmark problem of ``_problems.py`` in the
same internal coordinates (log k, log c within the same box) from the same starts, with
the same stopping tolerances as seatfit's engine, and finite-difference Jacobians:

- :func:`fit_lmfit`: ``lmfit.minimize(method="leastsq")`` (MINPACK ``lmdif``), forward
  differences; ``max_nfev = max_iterations * (n_free + 1)``, i.e. as many Jacobians as
  seatfit's engine may make trial steps.
- :func:`fit_scipy`: ``scipy.optimize.least_squares(method="trf", jac="2-point")``
  with the box as bounds; SciPy does not count the Jacobian's evaluations in
  ``max_nfev``, so ``max_nfev = max_iterations``.
- :func:`fit_de`: a global baseline, ``scipy.optimize.differential_evolution`` with
  its defaults (seeded) on the cost ``||r||^2`` over the box, its end point polished by
  :func:`fit_scipy`'s ``least_squares`` (instead of DE's own L-BFGS-B polish).
"""

from __future__ import annotations

from dataclasses import dataclass

# Imported here, not in the drivers, so that no timing includes the import.
import lmfit
import numpy as np
from scipy.optimize import differential_evolution, least_squares

from seatfit.models import dense_transmissibility


@dataclass(frozen=True)
class BaselineRun:
    """One fit of one start: final internal coordinates, cost ``||r||^2``, evaluations."""

    u: np.ndarray
    cost: float
    nfev: int
    success: bool


class NumpyResidual:
    """Weighted residual ``(|H_segment(theta(u))| - data) * weight`` of a benchmark problem.

    ``theta(u)`` puts ``exp(u)`` into the free positions of the fixed values ``base``.
    """

    def __init__(self, problem):
        self.model = problem.model
        self.frequency_hz = np.asarray(problem.frequency_hz, dtype=np.float64)
        self.segment = problem.segment_index
        self.base = np.asarray(problem.base, dtype=np.float64)
        self.free_index = np.asarray(problem.free_index)
        self.data = problem.data
        self.weight = problem.weight

    def __call__(self, u: np.ndarray) -> np.ndarray:
        theta = self.base.copy()
        theta[self.free_index] = np.exp(u)
        h = dense_transmissibility(self.model, theta, self.frequency_hz)[:, self.segment]
        return (np.abs(h) - self.data) * self.weight


def fd_jacobian(residual, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Residual and its forward-difference Jacobian (N, n), with MINPACK ``lmdif``'s
    steps ``h_j = sqrt(eps) |u_j|`` (``sqrt(eps)`` where ``u_j = 0``): n + 1 calls."""
    r = residual(u)
    jac = np.empty((r.size, u.size))
    for j in range(u.size):
        step = np.sqrt(np.finfo(np.float64).eps) * (abs(u[j]) or 1.0)
        shifted = u.copy()
        shifted[j] += step
        jac[:, j] = (residual(shifted) - r) / step
    return r, jac


def fit_lmfit(problem, u0: np.ndarray, tolerances: dict) -> BaselineRun:
    """``lmfit.minimize(leastsq)`` from ``u0`` (internal coordinates) within the box."""
    residual = NumpyResidual(problem)
    names = [f"u{i}" for i in range(u0.size)]
    params = lmfit.Parameters()
    for name, value, lo, hi in zip(names, u0, problem.lower, problem.upper, strict=True):
        params.add(name, value=float(value), min=float(lo), max=float(hi))

    def fcn(p):
        return residual(np.array([p[name].value for name in names]))

    out = lmfit.minimize(
        fcn,
        params,
        method="leastsq",
        max_nfev=tolerances["max_iterations"] * (u0.size + 1),
        ftol=tolerances["ftol"],
        xtol=tolerances["xtol"],
        gtol=tolerances["gtol"],
    )
    u = np.array([out.params[name].value for name in names])
    r = residual(u)
    return BaselineRun(u=u, cost=float(r @ r), nfev=int(out.nfev), success=bool(out.success))


def fit_scipy(problem, u0: np.ndarray, tolerances: dict) -> BaselineRun:
    """``scipy.optimize.least_squares(trf, 2-point)`` from ``u0`` within the box."""
    return _least_squares(NumpyResidual(problem), problem, u0, tolerances)


def fit_de(problem, seed: int, tolerances: dict) -> BaselineRun:
    """Differential evolution (seeded, SciPy's defaults) on the cost over the box, then
    ``least_squares`` from its end point; ``nfev`` counts both."""
    residual = NumpyResidual(problem)

    def cost(u):
        r = residual(u)
        return float(r @ r)

    found = differential_evolution(
        cost,
        list(zip(problem.lower, problem.upper, strict=True)),
        seed=seed,
        polish=False,
    )
    polished = _least_squares(residual, problem, found.x, tolerances)
    return BaselineRun(
        u=polished.u,
        cost=polished.cost,
        nfev=int(found.nfev) + polished.nfev,
        success=polished.success,
    )


def _least_squares(residual, problem, u0: np.ndarray, tolerances: dict) -> BaselineRun:
    out = least_squares(
        residual,
        np.clip(u0, problem.lower, problem.upper),
        jac="2-point",
        bounds=(problem.lower, problem.upper),
        method="trf",
        ftol=tolerances["ftol"],
        xtol=tolerances["xtol"],
        gtol=tolerances["gtol"],
        max_nfev=tolerances["max_iterations"],
    )
    r = residual(out.x)
    return BaselineRun(u=out.x, cost=float(r @ r), nfev=int(out.nfev), success=bool(out.success))
