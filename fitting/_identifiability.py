"""What the data determine: singular values of the scaled Jacobian at the optimum.

The Jacobian is taken in internal coordinates (log-parameters for positive physical
quantities), so a unit step is the same relative change for every parameter and the
singular values compare directly. A right singular vector ``v`` with a small singular
value ``s`` is a combination the data cannot see: moving the parameters along
``exp(t v)`` changes the residuals by only ``t s``. Its standard error is
``sigma / s`` (``sigma^2`` the residual variance), in log units.
"""

from __future__ import annotations

import math

import numpy as np

from seatfit.results import LOG_STDERR_LIMIT, Direction, Identifiability

#: Singular values below this fraction of the largest are numerically zero.
NUMERICAL_RANK_RTOL = 1e-10


def internal_covariance(jacobian: np.ndarray, sigma2: float) -> np.ndarray:
    """``sigma2 (J^T J)^-1`` from the SVD, with infinite variance along null directions.

    A pseudo-inverse would give zero variance along directions the data cannot see,
    i.e. confident numbers for what is undetermined; here every parameter with a
    component along a numerically-zero singular direction gets an infinite variance.
    """
    _, s, vt = np.linalg.svd(np.asarray(jacobian, float), full_matrices=False)
    zero = s <= NUMERICAL_RANK_RTOL * (s[0] if s.size else 1.0)
    inv_s2 = np.where(zero, 0.0, 1.0 / np.where(zero, 1.0, s) ** 2)
    cov = sigma2 * (vt.T * inv_s2) @ vt
    if np.any(zero):
        touched = np.any(np.abs(vt[zero]) > 1e-8, axis=0)
        cov[touched, :] = np.inf
        cov[:, touched] = np.inf
    return cov


def analyse(
    jacobian: np.ndarray,
    names: list[str] | tuple[str, ...],
    sigma2: float,
    flagged: tuple[str, ...],
    mass_scale_names: tuple[str, ...] = (),
) -> Identifiability:
    """Identifiability of the free parameters ``names`` from the data Jacobian.

    ``jacobian`` (N, n_free) is d(weighted residual)/d(internal coordinate);
    ``flagged`` the parameters whose 95 % interval spans more than
    :data:`SPAN_FACTOR`; ``mass_scale_names`` the free parameters that make up the
    overall mass scale (every m, k and c), used to name that direction in words.
    """
    names = list(names)
    _, s, vt = np.linalg.svd(np.asarray(jacobian, float), full_matrices=False)
    s_max = s[0] if s.size else 0.0
    sigma = math.sqrt(sigma2)
    with np.errstate(divide="ignore"):
        direction_stderr = np.where(s > 0, sigma / np.where(s > 0, s, 1.0), np.inf)
    numerically_zero = s <= NUMERICAL_RANK_RTOL * s_max
    weak = numerically_zero | (direction_stderr > LOG_STDERR_LIMIT)
    undetermined = tuple(
        Direction(
            singular_value=float(s[i]),
            log_stderr=float(direction_stderr[i]),
            components={n: float(v) for n, v in zip(names, vt[i], strict=True)},
            description=describe(vt[i], names, mass_scale_names),
        )
        for i in np.flatnonzero(weak)
    )
    condition = float(s_max / s[-1]) if s.size and s[-1] > 0 else math.inf
    return Identifiability(
        free_parameters=len(names),
        rank=int(np.sum(~weak)),
        numerical_rank=int(np.sum(~numerically_zero)),
        condition_number=condition,
        singular_values=tuple(float(x) for x in s),
        undetermined=undetermined,
        flagged=tuple(flagged),
    )


def describe(vector: np.ndarray, names: list[str], mass_scale_names: tuple[str, ...] = ()) -> str:
    """A singular vector in words: the mass scale, a ratio, a product or one parameter."""
    v = np.asarray(vector, float)
    v = v * np.sign(v[np.argmax(np.abs(v))])
    if mass_scale_names and len(mass_scale_names) == len(names):
        uniform = np.full(len(names), 1.0 / math.sqrt(len(names)))
        if abs(float(v @ uniform)) > 0.95:
            return "the overall mass scale (every m, k and c multiplied by the same factor)"
    order = np.argsort(-np.abs(v))
    major = [i for i in order if abs(v[i]) >= 0.3][:4] or [int(order[0])]
    if len(major) == 1:
        return f"{names[major[0]]} alone"
    up = [names[i] for i in major if v[i] > 0]
    down = [names[i] for i in major if v[i] < 0]
    if up and down:
        return f"the ratio {' * '.join(up)} / ({' * '.join(down)})"
    return f"the product {' * '.join(up)}"
