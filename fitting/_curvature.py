"""Second-order models of the cost for the trust-region loop (``_trust_region.py``).

The loop minimises ``F(u) = ||r(u)||^2``; its step needs ``H``, a model of the Hessian
of ``F / 2``, which is ``J^T J + S`` with ``S = sum_i r_i grad^2 r_i``. On curves that no
model fits exactly the residual stays large, so ``S`` is not small and Gauss-Newton's
``J^T J`` alone misjudges the curvature along the valleys of the larger models. A
:class:`Curvature` says where ``H`` comes from; each is a few lines, and the loop is
the same for all:

- :func:`exact`: ``H`` by central differences of the exact gradient ``J^T r``, one
  step of :data:`FD_STEP` per coordinate (relative for linear coordinates), evaluated
  with the point: ``2 n`` residual-and-Jacobian evaluations per point, exact to about
  ``FD_STEP^2`` relative. For polishing end points, where a few steps suffice.
- :func:`secant`: ``H = J^T J + S`` with ``S`` built up from the steps taken by the
  structured secant update of Dennis, Gay and Welsch (1981; NL2SOL's): after an
  accepted step ``s`` from ``(r, J)`` to ``(r+, J+)``, ``S`` is sized by
  ``tau = min(1, |s.y#| / |s.S s|)`` and then updated so that ``S+ s = y#``,
  ``y# = (J+ - J)^T r+`` (the change of the Jacobian seen by the new residual, the
  part of the gradient's change that ``J^T J`` does not model), by the symmetric
  rank-two formula weighted by ``y = J+^T r+ - J^T r``. Skipped when ``s.y <= 0``
  (``F`` not convex along the step): the update is then not positive along ``s``.
  ``S`` starts at zero, so the first step is Gauss-Newton's. One evaluation per point,
  as LM.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp

#: Central-difference step of the exact Hessian (internal units; relative for linear
#: coordinates): truncation ~ FD_STEP^2, rounding ~ eps / FD_STEP, both ~1e-10.
FD_STEP = 1e-5


class Curvature(NamedTuple):
    """Where the trust-region loop's ``H`` (n, n) comes from; ``carried`` (n, n) is
    what a point's state keeps of it.

    evaluate: ``u -> (r, J, extra)``, one call per iteration (the point's residual,
        Jacobian and whatever else the model needs there, ``extra`` (n, n));
    start: ``extra -> carried`` at the first point;
    hessian: ``(J, carried) -> H`` at the current point;
    update: ``(carried, extra+, s, (r, J), (r+, J+)) -> carried+`` after an accepted
        step ``s``.
    """

    evaluate: Callable
    start: Callable
    hessian: Callable
    update: Callable


def exact(both: Callable, log: jax.Array, base, args) -> Curvature:
    """``H`` by central differences of the exact gradient at every point (module)."""

    def evaluate(u):
        # A loop, not a vmap, and one loop for r, J and H, called once per iteration:
        # the compiled module holds the residual and Jacobian once per call site (vmapped
        # over 2n, 11dof with 12 curves took minutes to compile).
        step = FD_STEP * jnp.where(log, 1.0, jnp.maximum(jnp.abs(u), 1.0))
        shifts = jnp.diag(step)
        points = jnp.concatenate([u[None], u + shifts, u - shifts])

        def at(v):
            r, jac = both(v, base, args)
            return r, jac, jac.T @ r

        r, jac, g = jax.lax.map(at, points)
        n = u.shape[0]
        h = (g[1 : n + 1] - g[n + 1 :]) / (2.0 * step[:, None])
        return r[0], jac[0], 0.5 * (h + h.T)

    return Curvature(
        evaluate=evaluate,
        start=lambda extra: extra,
        hessian=lambda jac, carried: carried,
        update=lambda carried, extra, s, old, new: extra,
    )


def secant(both: Callable, log: jax.Array, base, args) -> Curvature:
    """``H = J^T J + S``, ``S`` by the Dennis-Gay-Welsch update (module)."""

    def evaluate(u):
        r, jac = both(u, base, args)
        return r, jac, jnp.zeros((u.shape[0], u.shape[0]), u.dtype)

    def update(carried, extra, s, old, new):
        (r, jac), (r_new, jac_new) = old, new
        y = jac_new.T @ r_new - jac.T @ r
        y_sharp = (jac_new - jac).T @ r_new
        s_s = s @ (carried @ s)
        tau = jnp.where(s_s != 0, jnp.minimum(1.0, jnp.abs(s @ y_sharp) / jnp.abs(s_s)), 1.0)
        sized = tau * carried
        w = y_sharp - sized @ s
        ys = y @ s
        ok = (ys > 0) & jnp.all(jnp.isfinite(y))
        d = jnp.where(ok, ys, 1.0)
        updated = sized + (jnp.outer(w, y) + jnp.outer(y, w)) / d - (w @ s) * jnp.outer(y, y) / d**2
        return jnp.where(ok, updated, carried)

    return Curvature(
        evaluate=evaluate,
        start=lambda extra: extra,
        hessian=lambda jac, carried: jac.T @ jac + carried,
        update=update,
    )


#: The curvatures by name (``compiled_trust_region``'s ``curvature``).
CURVATURES = {"exact": exact, "secant": secant}
