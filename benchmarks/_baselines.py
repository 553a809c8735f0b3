"""The baselines: the same response in plain numpy, fitted by lmfit and by SciPy.

:class:`NumpyResponse` is a vectorised numpy implementation of a model's
transmissibility (one batched ``np.linalg.solve`` over all frequencies), written once
and used by both baselines. Both fit the benchmark problem of ``_problems.py`` in the
same internal coordinates (log k, log c within the same box) from the same starts, with
the same stopping tolerances as seatfit's engine, and finite-difference Jacobians:

- :func:`fit_lmfit`: ``lmfit.minimize(method="leastsq")`` (MINPACK ``lmdif``), forward
  differences; ``max_nfev = max_iterations * (n_free + 1)``, i.e. as many Jacobians as
  seatfit's engine may make trial steps.
- :func:`fit_scipy`: ``scipy.optimize.least_squares(method="trf", jac="2-point")``
  with the box as bounds; SciPy does not count the Jacobian's evaluations in
  ``max_nfev``, so ``max_nfev = max_iterations``.
"""

from __future__ import annotations

from dataclasses import dataclass

# Imported here, not in the drivers, so that no timing includes the import.
import lmfit
import numpy as np
from scipy.optimize import least_squares


class NumpyResponse:
    """Transmissibility seat -> every segment of a model, vectorised over frequencies.

    ``A = K - w^2 M + j w C`` (F, n, n) is assembled with one matrix product from the
    per-link dynamic stiffness ``k + j w c`` and solved with one batched LAPACK call.
    """

    def __init__(self, model, frequency_hz):
        s = model.structure
        n = model.dof
        self.mass_index = s.mass_index
        self.stiffness_index = s.stiffness_index
        self.damping_index = s.damping_index
        # (L, n*n): row l is vec(e_l e_l^T), so z @ assembly = vec(E^T diag(z) E) per row.
        self.assembly = np.einsum("li,lj->lij", s.incidence, s.incidence).reshape(-1, n * n)
        self.seat_input = s.incidence * s.seat_link[:, None]  # (L, n)
        self.omega = 2.0 * np.pi * np.asarray(frequency_hz, dtype=np.float64)  # rad/s
        self.diagonal = np.arange(n)

    def transmissibility(self, theta: np.ndarray) -> np.ndarray:
        """Complex transmissibility (F, n) at ``theta`` (P,), SI units."""
        w = self.omega
        n = self.diagonal.size
        z = theta[self.stiffness_index] + 1j * w[:, None] * theta[self.damping_index]  # (F, L)
        a = (z @ self.assembly).reshape(-1, n, n)
        a[:, self.diagonal, self.diagonal] -= (w**2)[:, None] * theta[self.mass_index]
        b = z @ self.seat_input
        return np.linalg.solve(a, b[..., None])[..., 0]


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
        self.response = NumpyResponse(problem.model, problem.frequency_hz)
        self.segment = problem.segment_index
        self.base = np.asarray(problem.base, dtype=np.float64)
        self.free_index = np.asarray(problem.free_index)
        self.data = problem.data
        self.weight = problem.weight

    def __call__(self, u: np.ndarray) -> np.ndarray:
        theta = self.base.copy()
        theta[self.free_index] = np.exp(u)
        h = self.response.transmissibility(theta)[:, self.segment]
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
    residual = NumpyResidual(problem)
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
