"""Batched complex linear solves for small dense systems, written for XLA on a CPU.

The dynamic stiffness ``A = K - w^2 M + j w C`` of a seated-human model is complex
symmetric with a positive definite imaginary part (every link has a damper) and a
positive definite real part at low frequency. Such matrices factorise stably without
pivoting, so the solve is a fixed sequence of ``n`` vectorised Gauss-Jordan steps over
the whole frequency batch: no per-frequency LAPACK call, a graph that grows only
linearly with ``n``, and arithmetic that XLA fuses.

The JVP reuses the inverse (``dx = A^-1 (db - dA x)``), so a forward-mode Jacobian
with P tangents costs one inversion plus P matrix-vector products per frequency,
instead of P + 1 eliminations; reverse mode transposes the same linear rule.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp


def _gauss_jordan(a: jax.Array, rhs: jax.Array) -> jax.Array:
    """``a^-1 rhs`` for ``a`` of shape (..., n, n) and ``rhs`` of shape (..., n, m)."""
    n = a.shape[-1]
    aug = jnp.concatenate([a, rhs], axis=-1)
    rows = jnp.arange(n)[:, None]
    for k in range(n):
        pivot_row = aug[..., k, :] / aug[..., k, k, None]
        eliminated = aug - aug[..., :, k, None] * pivot_row[..., None, :]
        # Row k is replaced, not updated in place: subtracting it from itself would
        # leave rounding noise of the size of the row instead of an exact zero.
        aug = jnp.where(rows == k, pivot_row[..., None, :], eliminated)
    return aug[..., :, n:]


@jax.custom_jvp
def solve(a: jax.Array, b: jax.Array) -> jax.Array:
    """Solve ``a x = b`` for ``a`` (..., n, n) and ``b`` (..., n); returns x (..., n)."""
    return _gauss_jordan(a, b[..., None])[..., 0]


@solve.defjvp
def _solve_jvp(primals, tangents):
    a, b = primals
    da, db = tangents
    n = a.shape[-1]
    identity = jnp.broadcast_to(jnp.eye(n, dtype=a.dtype), a.shape)
    inverse_and_x = _gauss_jordan(a, jnp.concatenate([identity, b[..., None]], axis=-1))
    inverse, x = inverse_and_x[..., :n], inverse_and_x[..., n]
    dx = jnp.einsum("...ij,...j->...i", inverse, db - jnp.einsum("...ij,...j->...i", da, x))
    return x, dx
