"""The linear algebra of one Levenberg-Marquardt step (shapes of one start).

``J`` (N, n) is the Jacobian of the residual ``r`` (N,) in internal coordinates ``u``
(n,), ``D`` (n,) the column scaling. The step solves ``||J x + rhs||^2 + lam ||D x||^2``
from the SVD of ``J D^-1``, taken as a Householder QR of ``[J D^-1 | rhs]`` and the SVD
of its small ``R`` factor: ``J^T J`` is never formed, so ill-conditioned problems keep
their digits in float64.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp

from seatfit.fitting._parameters import Layout, expand

# Singular values of J D^-1 below eps * max(N, n) * (largest) count as zero in the
# Gauss-Newton step: that is the rounding level of the SVD itself.
_EPS = float(jnp.finfo(jnp.float64).eps)


def residual_and_jacobian(
    residual: Callable, layout: Layout, jacobian: str = "forward"
) -> Callable[..., tuple[jax.Array, jax.Array]]:
    """``f(u, base, args) -> (r (N,), J (N, n))`` with the exact Jacobian d r / d u."""
    differentiate = jax.jacfwd if jacobian == "forward" else jax.jacrev

    def both(u, base, args):
        def pair(v):
            r = residual(expand(layout, v, base), *args)
            return r, r

        jac, r = differentiate(pair, has_aux=True)(u)
        return r, jac

    return both


def _free_columns(jac, r, u, lo, hi):
    """``J`` with the columns of parameters held at a bound set to zero.

    A parameter on its lower (upper) bound whose gradient ``J_j . r`` is positive
    (negative) could only lower the cost by leaving the box: it is held there for this
    step, so the others move on the box's face instead of the step being clipped to
    nothing (projected steps along a face would otherwise shrink the trust region
    until the relative-reduction test stops the run short of a stationary point).
    """
    return jnp.where(held_at_bound(jac, r, u, lo, hi)[None, :], 0.0, jac)


def held_at_bound(jac, r, u, lo, hi):
    """(n,) bool: on a bound, with the gradient ``J^T r`` pointing out of the box."""
    g = jac.T @ r
    return ((u <= lo) & (g > 0)) | ((u >= hi) & (g < 0))


def _column_norms(jac):
    return jnp.sqrt(jnp.sum(jac * jac, axis=0))


def _finite(*arrays):
    return jnp.all(jnp.stack([jnp.all(jnp.isfinite(a)) for a in arrays]))


class _Spectrum(NamedTuple):
    """``J D^-1 = U diag(s) V^T`` as the LM step needs it: ``V``, ``s^2`` and a cut-off."""

    V: jax.Array  # (n, n)
    s2: jax.Array  # (n,) squared singular values
    cut: jax.Array  # () s^2 at or below this counts as zero in a Gauss-Newton step


def _spectrum(scaled_jac, rhs) -> tuple[_Spectrum, jax.Array]:
    """The spectrum of ``J D^-1`` (N, n) and ``p = s * U^T rhs`` for ``rhs`` (N,).

    Householder QR of ``[J D^-1 | rhs]`` gives ``R`` (n x n) and ``Q^T rhs``, then the
    SVD of ``R = U_R diag(s) V^T`` the rest (``U = Q U_R``): as accurate as the SVD of
    ``J D^-1`` itself (LAPACK's own tall-matrix path), with the large factorisation
    done by one QR without forming ``Q``.
    """
    rows, n = scaled_jac.shape
    augmented = jnp.concatenate([scaled_jac, rhs[:, None]], axis=1)
    if rows <= n:  # fewer residuals than unknowns: zero rows keep R square
        augmented = jnp.concatenate([augmented, jnp.zeros((n + 1 - rows, n + 1), augmented.dtype)])
    R = jnp.linalg.qr(augmented, mode="r")
    U, s, Vt = jnp.linalg.svd(R[:n, :n])
    top = jnp.max(s, initial=0.0) * _EPS * max(scaled_jac.shape)
    return _Spectrum(Vt.T, s * s, top * top), s * (U.T @ R[:n, n])


def _project(spectrum: _Spectrum, scaled_jac, rhs):
    """``p = V^T (J D^-1)^T rhs`` (= ``s * U^T rhs``)."""
    return spectrum.V.T @ (scaled_jac.T @ rhs)


def _damped_step(spectrum: _Spectrum, p, scale, damping):
    """Minimiser of ``||J x + rhs||^2 + damping ||D x||^2``, from ``p`` of ``rhs``."""
    return -(spectrum.V @ _ratio(p, spectrum.s2 + damping)) / scale


def _ratio(a, b):
    """``a / b`` with ``0 / 0 = 0``: a zero column (a held parameter) has ``p = s = 0``."""
    return jnp.where(b > 0, a / jnp.where(b > 0, b, 1.0), 0.0)


def _gauss_newton_step(spectrum: _Spectrum, p, scale):
    """Pseudo-inverse solution of ``J x = -rhs`` (tiny singular values dropped)."""
    kept = spectrum.s2 > spectrum.cut
    return -(spectrum.V @ jnp.where(kept, p / jnp.where(kept, spectrum.s2, 1.0), 0.0)) / scale
