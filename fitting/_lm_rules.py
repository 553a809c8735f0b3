"""The rules of a Levenberg-Marquardt trial step, as small functions chosen once per
compiled loop (after optimistix: a *descent* and a *damping rule*).

A descent turns the damping ``lam`` into a step: ``(state, spectrum, p, scaled, lam) ->
(v, h, ok)`` with ``v`` the damped Gauss-Newton step, ``h`` the step taken and ``ok``
false when the step must count as failed. A damping rule chooses ``lam`` before the
step, ``damping(state, spectrum, p) -> lam``, and updates it after,
``update(state, trial) -> (damping, radius, nu)`` from the :class:`Trial`. A new rule is
a new entry in :data:`DAMPING_RULES` or :data:`DESCENTS`; the loop does not change.
Shapes are those of one start (n free parameters).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp

from seatfit.fitting._lm_linear import _damped_step, _gauss_newton_step, _project, _ratio

# Newton iterations for the trust-region lam: the secular equation is solved from the
# SVD, and Newton on 1/||D v|| converges monotonically after the first iterate.
_SECULAR_ITERATIONS = 30


class Trial(NamedTuple):
    """What one trial step tells the damping rule (scalars unless said)."""

    lam: jax.Array  # damping the step was taken with
    v: jax.Array  # (n,) damped Gauss-Newton step
    jh: jax.Array  # (N,) J h, the linear change of the residual
    actual: jax.Array  # actual relative reduction of the cost (-inf if not finite)
    rho: jax.Array  # gain ratio actual / predicted
    accept: jax.Array  # bool: the step is taken
    finite: jax.Array  # bool: residual and Jacobian at the trial point are finite
    cost_try: jax.Array  # cost at the trial point
    step_norm: jax.Array  # ||D h||


class DampingRule(NamedTuple):
    """How ``lam`` is chosen before a step and updated after it (see the module)."""

    damping: Callable  # (state, spectrum, p) -> lam
    update: Callable  # (state, Trial) -> (damping, radius, nu)


def _trust_region_damping(s2, p, radius, damping, gauss_newton_norm):
    """Moré's ``lmpar`` on the SVD: ``lam >= 0`` with ``||D v(lam)|| = radius``.

    ``p = s U^T r``. Newton's method on ``1/radius - 1/||D v(lam)||`` (concave and
    increasing in ``lam``), started from the previous ``lam``; 0 when the Gauss-Newton
    step already fits in ``1.1 * radius`` (MINPACK's 10 % slack).
    """
    sg2 = p * p

    def newton(_, lam):
        d = s2 + lam
        norm = jnp.sqrt(jnp.sum(_ratio(sg2, d**2)))
        slope = jnp.sum(_ratio(sg2, d**3))
        step = (norm - radius) / radius * norm**2 / jnp.where(slope > 0, slope, 1.0)
        return jnp.maximum(lam + jnp.where(slope > 0, step, 0.0), 0.0)

    lam = jax.lax.fori_loop(0, _SECULAR_ITERATIONS, newton, damping)
    return jnp.where(gauss_newton_norm <= 1.1 * radius, 0.0, lam)


def _trust_region_lam(st, spectrum, p):
    gauss_newton = _gauss_newton_step(spectrum, p, st.scale)
    return _trust_region_damping(
        spectrum.s2, p, st.radius, st.damping, jnp.linalg.norm(st.scale * gauss_newton)
    )


def _trust_region_update(st, t: Trial):
    # MINPACK lmder: after a poor step shrink the radius by the quadratic
    # interpolation factor (clamped to [0.1, 0.5]); after a good step or a
    # Gauss-Newton step set it to twice the step.
    radius = jnp.where(st.iterations == 0, jnp.minimum(st.radius, t.step_norm), st.radius)
    dirder = -(t.jh @ t.jh + t.lam * jnp.sum((st.scale * t.v) ** 2)) / st.cost
    temp = jnp.where(
        t.actual >= 0, 0.5, 0.5 * dirder / jnp.where(t.finite, dirder + 0.5 * t.actual, -1.0)
    )
    temp = jnp.where((t.cost_try >= 100.0 * st.cost) | ~t.finite | (temp < 0.1), 0.1, temp)
    temp = jnp.minimum(temp, 0.5)
    poor = t.rho <= 0.25
    good = (t.lam == 0) | (t.rho >= 0.75)
    radius = jnp.where(
        poor,
        temp * jnp.minimum(radius, 10.0 * t.step_norm),
        jnp.where(good, 2.0 * t.step_norm, radius),
    )
    damping = jnp.where(poor, t.lam / temp, jnp.where(good, 0.5 * t.lam, t.lam))
    return damping, radius, st.nu


def _current_lam(st, spectrum, p):
    return st.damping


def _nielsen_update(st, t: Trial):
    # Nielsen (1999): on success lam *= max(1/3, 1 - (2 rho - 1)^3) and nu = 2, on
    # failure lam *= nu and nu *= 2.
    shrink = st.damping * jnp.maximum(1.0 / 3.0, 1.0 - (2.0 * t.rho - 1.0) ** 3)
    damping = jnp.where(t.accept, shrink, st.damping * st.nu)
    nu = jnp.where(t.accept, 2.0, 2.0 * st.nu)
    return damping, st.radius, nu


def _marquardt_update(st, t: Trial):
    # Marquardt (1963): lam / 10 on success, lam * 10 on failure.
    damping = jnp.where(t.accept, st.damping / 10.0, st.damping * 10.0)
    return damping, st.radius, st.nu


#: ``LMOptions.damping_update`` -> its rule.
DAMPING_RULES = {
    "trust-region": DampingRule(_trust_region_lam, _trust_region_update),
    "nielsen": DampingRule(_current_lam, _nielsen_update),
    "marquardt": DampingRule(_current_lam, _marquardt_update),
}


def damped_descent(r_of_u: Callable, acceleration_ratio: float) -> Callable:
    """The damped Gauss-Newton step ``v(lam)``, taken as it is."""

    def descent(st, spectrum, p, scaled, lam):
        v = _damped_step(spectrum, p, st.scale, lam)
        return v, v, jnp.asarray(True)

    return descent


def geodesic_descent(r_of_u: Callable, acceleration_ratio: float) -> Callable:
    """``v + a/2`` with geodesic acceleration ``a`` (Transtrum and Sethna 2012).

    ``a`` solves the damped system with ``r`` replaced by the second directional
    derivative ``d^2 r(u + t v) / dt^2`` (nested forward-mode JVPs of ``r_of_u``),
    projected through ``(J D^-1)^T``; the step fails when
    ``||D a|| > acceleration_ratio ||D v||``.
    """

    def descent(st, spectrum, p, scaled, lam):
        v = _damped_step(spectrum, p, st.scale, lam)
        rvv = jax.jvp(lambda x: jax.jvp(r_of_u, (x,), (v,))[1], (st.u,), (v,))[1]
        a = _damped_step(spectrum, _project(spectrum, scaled, rvv), st.scale, lam)
        anorm = jnp.linalg.norm(st.scale * a)
        ok = jnp.isfinite(anorm) & (anorm <= acceleration_ratio * jnp.linalg.norm(st.scale * v))
        return v, v + 0.5 * jnp.where(jnp.isfinite(a), a, 0.0), ok

    return descent


#: ``LMOptions.acceleration`` -> ``make(r_of_u, acceleration_ratio) -> descent``.
DESCENTS = {"none": damped_descent, "geodesic": geodesic_descent}
