"""Trust-region steps on a second-order model of the cost, for bounded least squares.

Why: on curves that no model fits exactly the residual at the optimum is large, so
the Gauss-Newton matrix ``J^T J`` misses the term ``sum_i r_i grad^2 r_i`` of the
Hessian, and the valleys around the optima of the larger models have directions of
slightly negative curvature that Gauss-Newton cannot see: Levenberg-Marquardt crawls
along them and stops (or runs out of iterations) short of the minimum. Steps on a model
with that term (``_curvature.py``: the exact Hessian, or the structured secant of
NL2SOL), inside a trust region, follow such directions.

Problem: minimise ``F(u) = ||r(u)||^2`` over the internal box ``lo <= u <= hi`` (as in
``_levenberg_marquardt.py``), from given points. One iteration at ``u``:

1. ``g = J^T r`` (half the gradient of ``F``) and ``H``, the model of the Hessian of
   ``F / 2`` that the :class:`~seatfit.fitting._curvature.Curvature` gives.
2. Parameters held at a bound by the gradient are left out (as in LM).
3. The step minimises ``2 g.s + s^T H s`` over ``||D s|| <= radius`` (``D``: the
   identity, i.e. internal units, where a log coordinate's unit is an e-fold): from
   the eigenvectors of the scaled ``H``, the multiplier by Newton's method on the
   secular equation, and Moré and Sorensen's (1983) completion along the lowest
   eigenvector in the hard case. An indefinite ``H`` gives a step to the trust-region boundary.
4. Coordinates the step would take out of the box are put on their bound and the
   step of the others minimises the model with that part fixed (clipping alone can
   turn the step uphill). Gain ratio ``rho`` of the actual to the predicted
   reduction; accepted when ``rho > 1e-4``; radius quartered when ``rho < 1/4``,
   doubled when ``rho > 3/4`` on the boundary.

Stopping uses :class:`~seatfit.fitting.LMOptions`' ``gtol`` (largest cosine between
the residual and a free Jacobian column), ``ftol``, ``xtol`` and ``max_iterations``
with the engine's status codes; ``xtol`` is tested on every step, accepted or
not, as in LM, and a radius below ``xtol`` of ``||D u||`` is ``NO_PROGRESS``.
Scheduling in lanes is the LM engine's: the first iteration of a point evaluates it,
each later one its trial step.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache
from typing import NamedTuple

import jax
import jax.numpy as jnp

from seatfit.fitting._curvature import CURVATURES
from seatfit.fitting._levenberg_marquardt import (
    LMOptions,
    _column_norms,
    _finite,
    _Loop,
    _ratio,
    _scheduled,
    frozen,
    held_at_bound,
    residual_and_jacobian,
)
from seatfit.fitting._parameters import Layout
from seatfit.results import _status

_ACCEPT_RATIO = 1e-4
_SECULAR_ITERATIONS = 40


class TrustRegionState(NamedTuple):
    """Loop state of one point (n free parameters, N residuals)."""

    u: jax.Array  # (n,)
    r: jax.Array  # (N,)
    jac: jax.Array  # (N, n)
    cost: jax.Array  # ()
    carried: jax.Array  # (n, n) what the curvature keeps of H at u
    scale: jax.Array  # (n,) D
    radius: jax.Array  # () for ||D s||
    iterations: jax.Array
    njev: jax.Array
    status: jax.Array
    started: jax.Array  # () bool: the start point has been evaluated


def _subproblem(hess, grad, radius):
    """``s`` minimising ``2 g.s + s^T H s`` over ``||s|| <= radius`` (scaled units)."""
    w, V = jnp.linalg.eigh(hess)
    a = V.T @ grad
    low = jnp.maximum(0.0, -w[0])
    # Start just right of the pole so that ||s(lam)|| >= radius unless in the hard case.
    lam0 = low + 1e-12 * jnp.maximum(jnp.max(jnp.abs(w)), 1.0)
    a2 = a * a

    def norm(lam):
        return jnp.sqrt(jnp.sum(_ratio(a2, (w + lam) ** 2)))

    def newton(_, lam):
        d = w + lam
        n = jnp.sqrt(jnp.sum(_ratio(a2, d**2)))
        slope = jnp.sum(_ratio(a2, d**3))
        step = (n - radius) / radius * n**2 / jnp.where(slope > 0, slope, 1.0)
        return jnp.maximum(lam + jnp.where(slope > 0, step, 0.0), lam0)

    interior = (w[0] > 0) & (norm(0.0) <= radius)
    hard = ~interior & (norm(lam0) <= radius)
    lam = jax.lax.fori_loop(0, _SECULAR_ITERATIONS, newton, lam0)
    lam = jnp.where(interior, 0.0, jnp.where(hard, lam0, lam))
    s = -(V @ _ratio(a, w + lam))
    # Hard case: complete along the lowest eigenvector up to the boundary.
    tau = jnp.sqrt(jnp.maximum(radius**2 - s @ s, 0.0))
    return jnp.where(hard, s + tau * V[:, 0], s)


def _masked_step(hess, grad, free, scale, radius, fixed):
    """(n,) step of the free coordinates (zero elsewhere) minimising the model
    ``2 g.s + s^T H s`` over ``||D s|| <= radius``, the other coordinates' step held
    at ``fixed`` (which enters through the linear term ``g + H fixed``)."""
    both_free = free[:, None] & free[None, :]
    eye = jnp.eye(grad.size, dtype=grad.dtype)
    scaled = jnp.where(both_free, hess / jnp.outer(scale, scale), eye)
    linear = grad + hess @ fixed
    s_scaled = _subproblem(scaled, jnp.where(free, linear / scale, 0.0), radius)
    return jnp.where(free, s_scaled / scale, 0.0)


def _loop(
    residual, layout: Layout, options: LMOptions, curvature: str, base, lo, hi, args
) -> _Loop:
    both = jax.jit(residual_and_jacobian(residual, layout, options.jacobian))
    log = jnp.asarray(layout.log_free, dtype=bool)
    model = CURVATURES[curvature](both, log, base, args)

    def init(u0) -> TrustRegionState:
        u0 = jnp.clip(u0, lo, hi)
        shapes = jax.eval_shape(model.evaluate, u0)
        r, jac, carried = (jnp.zeros(a.shape, a.dtype) for a in shapes)
        return TrustRegionState(
            u=u0,
            r=r,
            jac=jac,
            cost=jnp.asarray(0.0),
            carried=carried,
            scale=jnp.ones_like(u0),
            radius=jnp.asarray(1.0),
            iterations=jnp.asarray(0),
            njev=jnp.asarray(0),
            status=jnp.asarray(_status.RUNNING),
            started=jnp.asarray(False),
        )

    def iterate(st: TrustRegionState) -> TrustRegionState:
        # One evaluation per iteration, at the start point (first) or the trial point,
        # so the compiled loop holds the model and its derivatives once.
        free = ~held_at_bound(st.jac, st.r, st.u, lo, hi)
        jac = jnp.where(free[None, :], st.jac, 0.0)
        g = jac.T @ st.r
        norms = _column_norms(jac)
        cosines = jnp.where(norms > 0, jnp.abs(g) / (norms * jnp.sqrt(st.cost)), 0.0)
        gtol_met = jnp.max(cosines, initial=0.0) <= options.gtol

        hess = model.hessian(st.jac, st.carried)
        none = jnp.zeros_like(g)
        s_model = _masked_step(hess, g, free, st.scale, st.radius, none)
        # Coordinates the step takes out of the box go to their bound, and the others
        # minimise the model with that part of the step fixed: clipping alone can turn
        # the step uphill, and every such rejected step quarters the radius.
        leaving = free & ((st.u + s_model > hi) | (st.u + s_model < lo))
        s_bound = jnp.where(leaving, jnp.clip(st.u + s_model, lo, hi) - st.u, 0.0)
        left = jnp.sqrt(jnp.maximum(st.radius**2 - jnp.sum((st.scale * s_bound) ** 2), 0.0))
        s_rest = _masked_step(hess, g, free & ~leaving, st.scale, left, s_bound)
        s_model = jnp.where(jnp.any(leaving), s_bound + s_rest, s_model)
        u_try = jnp.clip(st.u + s_model, lo, hi)
        s = u_try - st.u
        predicted = -(2.0 * (g @ s) + s @ (hess @ s)) / st.cost
        r_try, j_try, extra = model.evaluate(jnp.where(st.started, u_try, st.u))
        finite = _finite(r_try, j_try, extra)
        first = st._replace(
            r=r_try,
            jac=j_try,
            cost=r_try @ r_try,
            carried=model.start(extra),
            njev=jnp.asarray(1),
            status=jnp.where(
                ~finite,
                _status.NOT_FINITE,
                jnp.where(r_try @ r_try == 0, _status.FTOL, _status.RUNNING),
            ),
            started=jnp.asarray(True),
        )
        cost_try = r_try @ r_try
        actual = jnp.where(finite, 1.0 - cost_try / st.cost, -jnp.inf)
        rho = jnp.where(predicted > 0, actual / predicted, -jnp.inf)
        accept = finite & (rho > _ACCEPT_RATIO)
        step_norm = jnp.linalg.norm(st.scale * s)
        radius = jnp.where(
            rho < 0.25,
            0.25 * jnp.minimum(st.radius, jnp.where(step_norm > 0, step_norm, st.radius)),
            jnp.where((rho > 0.75) & (step_norm >= 0.9 * st.radius), 2.0 * st.radius, st.radius),
        )
        iterations = st.iterations + 1
        reference = jnp.where(log, 1.0, jnp.abs(st.u) + options.xtol)
        ftol_met = (jnp.abs(actual) <= options.ftol) & (predicted <= options.ftol) & (rho <= 2.0)
        # As in LM, a rejected step counts: the radius only shrinks after it, so what a
        # later step could still move is below xtol too.
        xtol_met = jnp.all(jnp.abs(s) <= options.xtol * reference)
        cost = jnp.where(accept, cost_try, st.cost)
        scale = st.scale
        small = radius <= options.xtol * jnp.maximum(jnp.linalg.norm(scale * st.u), 1.0)
        status = jnp.select(
            [ftol_met | (cost == 0), xtol_met, iterations >= options.max_iterations, small],
            [_status.FTOL, _status.XTOL, _status.MAX_ITERATIONS, _status.NO_PROGRESS],
            _status.RUNNING,
        )
        carried = jnp.where(
            accept,
            model.update(st.carried, extra, s, (st.r, st.jac), (r_try, j_try)),
            st.carried,
        )
        stepped = TrustRegionState(
            u=jnp.where(accept, u_try, st.u),
            r=jnp.where(accept, r_try, st.r),
            jac=jnp.where(accept, j_try, st.jac),
            cost=cost,
            carried=carried,
            scale=scale,
            radius=radius,
            iterations=iterations,
            njev=st.njev + accept.astype(st.njev.dtype),
            status=status,
            started=st.started,
        )
        # A point meeting gtol stops without stepping.
        stepped = jax.tree.map(
            lambda a, b: jnp.where(gtol_met, a, b),
            st._replace(status=jnp.asarray(_status.GTOL)),
            stepped,
        )
        return frozen(st, jax.tree.map(lambda a, b: jnp.where(st.started, a, b), stepped, first))

    return _Loop(init, iterate)


@lru_cache(maxsize=128)
def compiled_trust_region(
    residual: Callable, layout: Layout, options: LMOptions, curvature: str
) -> Callable:
    """``run(u0 (S, n), base (P,), lo (n,), hi (n,), args, count=None) -> LMResult``
    (compiled): every start (the first ``count``, where given) through the loop with the
    named curvature (``_curvature.CURVATURES``)."""

    def run(u0, base, lo, hi, args, count=None):
        loop = _loop(residual, layout, options, curvature, base, lo, hi, args)
        return _scheduled(loop, u0, options.lanes, count)

    return jax.jit(run)
