"""Levenberg-Marquardt in JAX: many starts in one compiled call, a few lanes at a time.

Problem: minimise ``F(u) = ||r(u)||^2`` over the internal box ``lo <= u <= hi``, where
``r(u) = residual(to_physical(u), *args)`` (N,) and ``u`` (n,) are the internal
coordinates of the free parameters.

One iteration (one *trial step*) at the current point ``u`` with residual ``r`` and
exact Jacobian ``J`` (``jax.jacfwd`` or ``jax.jacrev``):

1. Scaling: ``D`` is the running maximum of the column norms of ``J`` (MINPACK's
   ``mode=1``), so steps do not depend on the units of the parameters.
2. Step: ``v(lam)`` minimises ``||J v + r||^2 + lam ||D v||^2``, from the SVD of
   ``J D^-1`` (``v = -D^-1 V diag(s / (s^2 + lam)) U^T r``), taken as a Householder
   QR of ``[J D^-1 | r]`` and the SVD of its small ``R`` factor (n x n). This never
   forms ``J^T J``, so it keeps full accuracy on ill-conditioned problems (NIST's
   higher-difficulty set) in float64; every ``lam`` costs one small matrix product.
3. Damping (``damping_update``): ``"trust-region"`` (default) is Moré's (1978)
   MINPACK scheme: ``lam`` is the root of ``||D v(lam)|| = radius`` (0 when the
   Gauss-Newton step fits inside), and the radius shrinks after a poor step and
   grows after a good one. ``"nielsen"`` and ``"marquardt"`` update ``lam`` directly.
4. Optional geodesic acceleration (Transtrum and Sethna 2012): ``a`` solves the same
   damped system with ``r`` replaced by the exact second directional derivative
   ``d^2 r(u + t v) / dt^2`` (nested forward-mode JVPs), projected through
   ``(J D^-1)^T`` since ``Q`` is not formed (a correction term: the lost digits of
   its ill-determined components do not matter); the step is ``v + a/2``, and
   a step with ``||D a|| > acceleration_ratio ||D v||`` counts as failed.
5. Bounds: the trial point is projected (clipped) onto the internal box; the
   predicted reduction and the step length use the projected step ``h``.
6. Gain ratio ``rho = actual / predicted reduction of F``; the step is accepted when
   ``rho > 1e-4`` and the trial residual and Jacobian are finite (a non-finite trial
   is a failed step, not a crash).

Stopping (MINPACK-like semantics, checked at every trial; codes in ``_status``):

- ``GTOL``: before a step, ``max_j |J_j . r| / (||J_j|| ||r||) <= gtol``.
- ``FTOL``: ``|actual| <= ftol`` and ``predicted <= ftol`` (both relative to ``F``)
  and ``rho <= 2``; or ``F`` is exactly 0.
- ``XTOL``: every component of the step is small, ``|h_i| <= xtol (|u_i| + xtol)``
  (GSL's test), or ``|h_i| <= xtol`` for a log coordinate, whose step is already
  relative. MINPACK's ``||D h|| <= xtol ||D u||`` is not used: after a few failed
  steps it stops runs whose progress lies in a parameter with a small scale (NIST
  MGH17 from start 1).
- ``MAX_ITERATIONS``: ``max_iterations`` trial steps were made.
- ``NO_PROGRESS``: ``lam`` exceeded ``max_damping``.
- ``NOT_FINITE``: the residual or Jacobian is not finite at the start point.

Two additions to MINPACK, both generic:

- Restarts: on ``FTOL``, ``XTOL`` or ``NO_PROGRESS``, when the running-max scale of
  some column is more than 10 times its current norm, the run restarts (up to
  ``restarts`` times) from the point reached, with the scaling reset to the current
  column norms and a fresh radius. Stale scaling freezes a parameter whose column has
  shrunk by orders of magnitude along the path (NIST MGH17 from start 1 stalls that
  way, with one parameter damped 12 orders of magnitude too strongly); at a true
  minimum a restart stops again within a few steps.
- Refinement: after convergence, up to ``refine_steps`` full Gauss-Newton steps,
  each kept only while the next Gauss-Newton correction is at most 3/4 of the
  previous one (Deuflhard's restricted monotonicity test for a full step). Near the
  minimum the change of ``F`` drowns in its rounding error, so the gain ratio can no
  longer tell a good step from a bad one, while the Gauss-Newton correction,
  computed from ``J`` and ``r``, still can; this recovers the digits a ratio test
  would leave.

Scheduling (``lanes``): the compiled loop holds ``L = min(lanes, S)`` lanes, each
running one start; the lanes make their trial steps together (vmapped). When a lane's
start stops, that start is refined and stored in its own output slot, and the lane
takes the next pending start (its initial residual and Jacobian are evaluated then,
one lane at a time); the loop ends when every start is stored. Starts need very
different numbers of iterations (4dof benchmark, 64 starts: a mean of 275, a maximum
of 2000), so one vmapped loop over all ``S`` starts, which runs until the
slowest one stops, pays ``S`` times the longest run; the lanes pay about the sum of
the runs, plus the tail where fewer than ``L`` starts are left. A stopped start's state
is frozen explicitly, so a lane that has nothing left to run changes nothing, and a
start's result and iteration count are its own: at a given ``L`` they do not depend on
which starts run beside it, bit for bit. (XLA may sum in another order for another
batch width, so another ``L`` can differ by rounding.)

No start is abandoned early for lagging behind the others. On the 24 fits of the demo
ranking (4 models, full fit and 5 hold-out folds, 64 starts each), the start that ends
best was up to 1,960 times the final best cost after 40 trial steps (11dof), so
stopping starts 1.5 times above the final best at step 40 would have saved 43 % of the
steps but lost the best start in 4 of the 24 fits; the loosest rule that lost none
(4 times the best, at step 80) saved 5 %.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import jax
import jax.numpy as jnp

from seatfit._errors import FitError
from seatfit.fitting import _status
from seatfit.fitting._parameters import Layout, expand

DAMPING_UPDATES = ("trust-region", "nielsen", "marquardt")
ACCELERATIONS = ("none", "geodesic")
JACOBIANS = ("forward", "reverse")

# MINPACK's acceptance threshold on the gain ratio: a step must achieve at least this
# fraction of the reduction its linear model predicts.
_ACCEPT_RATIO = 1e-4
# Singular values of J D^-1 below eps * max(N, n) * (largest) count as zero in the
# Gauss-Newton step: that is the rounding level of the SVD itself.
_EPS = float(jnp.finfo(jnp.float64).eps)
# Newton iterations for the trust-region lam: the secular equation is solved from the
# SVD, and Newton on 1/||D v|| converges monotonically after the first iterate.
_SECULAR_ITERATIONS = 30
# Deuflhard's restricted monotonicity test for a full step: the next Gauss-Newton
# correction must be at most 1 - 1/4 of the previous one.
_CONTRACTION = 0.75
# A restart is worth it only when the running-max scale of some column exceeds its
# current norm by this factor (the scaling has gone stale along the path).
_STALE_SCALE = 10.0


@dataclass(frozen=True)
class LMOptions:
    """Settings of the Levenberg-Marquardt engine (tolerances also go to other methods).

    max_iterations:
        Most trial steps per start, accepted or not (restarts and refinement steps
        included). ``lmfit`` and ``scipy`` get it as their limit on evaluations.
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
        Starts run side by side in the compiled loop (see the module); results depend
        on it only through rounding. On a CPU a trial step costs less per lane as the
        width grows up to 8 and little less beyond (2-core machine, 4dof: 142, 79, 62
        and 53 us per lane at 1, 4, 8 and 16 lanes), while wider lanes idle longer
        behind the slowest starts: 8 and 16 fitted 64 starts equally fast. Wider
        batches suit accelerators. Other methods ignore it.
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


class LMState(NamedTuple):
    """Loop state of one start (n free parameters, N residuals)."""

    u: jax.Array  # (n,) internal coordinates
    r: jax.Array  # (N,) residual at u
    jac: jax.Array  # (N, n) d r / d u at u
    cost: jax.Array  # () ||r||^2
    scale: jax.Array  # (n,) D
    damping: jax.Array  # () lam
    radius: jax.Array  # () trust radius for ||D h|| ("trust-region")
    nu: jax.Array  # () Nielsen's growth factor
    iterations: jax.Array  # () trial steps made
    njev: jax.Array  # () Jacobians kept (accepted points, start included)
    restarts: jax.Array  # () restarts left
    status: jax.Array  # () status code, RUNNING while going


class LMResult(NamedTuple):
    """Final state of every start, batched along the first axis (S, ...)."""

    u: jax.Array  # (S, n)
    r: jax.Array  # (S, N)
    jac: jax.Array  # (S, N, n)
    cost: jax.Array  # (S,)
    iterations: jax.Array  # (S,)
    njev: jax.Array  # (S,)
    status: jax.Array  # (S,)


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
    """Minimiser of ``||J x + rhs||^2 + lam ||D x||^2``, from ``p`` of ``rhs``."""
    return -(spectrum.V @ _ratio(p, spectrum.s2 + damping)) / scale


def _ratio(a, b):
    """``a / b`` with ``0 / 0 = 0``: a zero column (a held parameter) has ``p = s = 0``."""
    return jnp.where(b > 0, a / jnp.where(b > 0, b, 1.0), 0.0)


def _gauss_newton_step(spectrum: _Spectrum, p, scale):
    """Pseudo-inverse solution of ``J x = -rhs`` (tiny singular values dropped)."""
    kept = spectrum.s2 > spectrum.cut
    return -(spectrum.V @ jnp.where(kept, p / jnp.where(kept, spectrum.s2, 1.0), 0.0)) / scale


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


class _Loop(NamedTuple):
    """The per-start pieces of the engine, for one problem (shapes of one start)."""

    start: Callable  # u0 (n,) -> LMState at the (clipped) start point
    step: Callable  # LMState -> LMState after one trial step; a stopped state is kept
    finish: Callable  # LMState -> LMState after refinement (the final state)


def _loop(residual, layout, options: LMOptions, base, lo, hi, args) -> _Loop:
    # One jitted function for the residual and Jacobian: the start, the step and the
    # refinement call it with the same shapes, so it is traced once, not three times.
    both = jax.jit(residual_and_jacobian(residual, layout, options.jacobian))
    log = jnp.asarray(layout.log_free, dtype=bool)

    def r_of_u(u):
        return residual(expand(layout, u, base), *args)

    def fresh(jac, u, old_scale):
        # Scaling, damping and radius at the start and at a restart: the scale is the
        # current column norms (a zero column keeps its old scale).
        norms = _column_norms(jac)
        scale = jnp.where(norms > 0, norms, old_scale)
        top = jnp.max((norms / scale) ** 2, initial=0.0)
        damping = options.initial_damping * jnp.where(top > 0, top, 1.0)
        xnorm = jnp.linalg.norm(scale * u)
        radius = options.initial_radius * jnp.where(xnorm > 0, xnorm, 1.0)
        return scale, damping, radius

    def start(u0) -> LMState:
        u0 = jnp.clip(u0, lo, hi)
        r0, j0 = both(u0, base, args)
        cost0 = r0 @ r0
        scale0, damping0, radius0 = fresh(j0, u0, jnp.ones_like(u0))
        status0 = jnp.where(
            ~_finite(r0, j0), _status.NOT_FINITE, jnp.where(cost0 == 0, _status.FTOL, 0)
        )
        return LMState(
            u=u0,
            r=r0,
            jac=j0,
            cost=cost0,
            scale=scale0,
            damping=damping0,
            radius=radius0,
            nu=jnp.asarray(2.0),
            iterations=jnp.asarray(0),
            njev=jnp.asarray(1),
            restarts=jnp.asarray(options.restarts),
            status=jnp.asarray(status0),
        )

    def step(st: LMState) -> LMState:
        # Parameters held at a bound by the gradient take no part in the step.
        jac = _free_columns(st.jac, st.r, st.u, lo, hi)
        scaled = jac / st.scale
        spectrum, p = _spectrum(scaled, st.r)
        norms = _column_norms(jac)
        cosines = jnp.where(norms > 0, jnp.abs(jac.T @ st.r) / (norms * jnp.sqrt(st.cost)), 0.0)
        gtol_met = jnp.max(cosines, initial=0.0) <= options.gtol

        if options.damping_update == "trust-region":
            gauss_newton = _gauss_newton_step(spectrum, p, st.scale)
            lam = _trust_region_damping(
                spectrum.s2, p, st.radius, st.damping, jnp.linalg.norm(st.scale * gauss_newton)
            )
        else:
            lam = st.damping
        v = _damped_step(spectrum, p, st.scale, lam)
        if options.acceleration == "geodesic":
            rvv = jax.jvp(lambda x: jax.jvp(r_of_u, (x,), (v,))[1], (st.u,), (v,))[1]
            a = _damped_step(spectrum, _project(spectrum, scaled, rvv), st.scale, lam)
            anorm = jnp.linalg.norm(st.scale * a)
            accel_ok = jnp.isfinite(anorm) & (
                anorm <= options.acceleration_ratio * jnp.linalg.norm(st.scale * v)
            )
            h = v + 0.5 * jnp.where(jnp.isfinite(a), a, 0.0)
        else:
            accel_ok = jnp.asarray(True)
            h = v

        u_try = jnp.clip(st.u + h, lo, hi)
        h = u_try - st.u
        jh = jac @ h
        predicted = -(2.0 * (st.r @ jh) + jh @ jh) / st.cost
        r_try, j_try = both(u_try, base, args)
        cost_try = r_try @ r_try
        finite = _finite(r_try, j_try)
        actual = jnp.where(finite, 1.0 - cost_try / st.cost, -jnp.inf)
        rho = jnp.where((predicted > 0) & accel_ok, actual / predicted, -jnp.inf)
        accept = finite & (rho > _ACCEPT_RATIO)
        step_norm = jnp.linalg.norm(st.scale * h)

        radius, nu = st.radius, st.nu
        if options.damping_update == "trust-region":
            # MINPACK lmder: after a poor step shrink the radius by the quadratic
            # interpolation factor (clamped to [0.1, 0.5]); after a good step or a
            # Gauss-Newton step set it to twice the step.
            radius = jnp.where(st.iterations == 0, jnp.minimum(radius, step_norm), radius)
            dirder = -(jh @ jh + lam * jnp.sum((st.scale * v) ** 2)) / st.cost
            temp = jnp.where(
                actual >= 0, 0.5, 0.5 * dirder / jnp.where(finite, dirder + 0.5 * actual, -1.0)
            )
            temp = jnp.where((cost_try >= 100.0 * st.cost) | ~finite | (temp < 0.1), 0.1, temp)
            temp = jnp.minimum(temp, 0.5)
            poor = rho <= 0.25
            good = (lam == 0) | (rho >= 0.75)
            radius = jnp.where(
                poor,
                temp * jnp.minimum(radius, 10.0 * step_norm),
                jnp.where(good, 2.0 * step_norm, radius),
            )
            damping = jnp.where(poor, lam / temp, jnp.where(good, 0.5 * lam, lam))
        elif options.damping_update == "nielsen":
            shrink = st.damping * jnp.maximum(1.0 / 3.0, 1.0 - (2.0 * rho - 1.0) ** 3)
            damping = jnp.where(accept, shrink, st.damping * st.nu)
            nu = jnp.where(accept, 2.0, 2.0 * st.nu)
        else:
            damping = jnp.where(accept, st.damping / 10.0, st.damping * 10.0)

        u = jnp.where(accept, u_try, st.u)
        jac = jnp.where(accept, j_try, st.jac)
        cost = jnp.where(accept, cost_try, st.cost)
        scale = jnp.where(accept, jnp.maximum(st.scale, _column_norms(j_try)), st.scale)
        iterations = st.iterations + 1
        # xtol is relative per parameter: a log coordinate's step is already relative.
        reference = jnp.where(log, 1.0, jnp.abs(u) + options.xtol)

        ftol_met = (jnp.abs(actual) <= options.ftol) & (predicted <= options.ftol) & (rho <= 2.0)
        xtol_met = jnp.all(jnp.abs(h) <= options.xtol * reference)
        status = jnp.select(
            [
                ftol_met | (cost == 0),
                xtol_met,
                iterations >= options.max_iterations,
                damping > options.max_damping,
            ],
            [_status.FTOL, _status.XTOL, _status.MAX_ITERATIONS, _status.NO_PROGRESS],
            _status.RUNNING,
        )
        norms = _column_norms(jac)
        stale = jnp.any((norms > 0) & (scale > _STALE_SCALE * norms))
        stopping = (
            (status == _status.FTOL) | (status == _status.XTOL) | (status == _status.NO_PROGRESS)
        )
        restart = (st.restarts > 0) & stale & (cost > 0) & stopping
        scale_r, damping_r, radius_r = fresh(jac, u, scale)
        stepped = LMState(
            u=u,
            r=jnp.where(accept, r_try, st.r),
            jac=jac,
            cost=cost,
            scale=jnp.where(restart, scale_r, scale),
            damping=jnp.where(restart, damping_r, damping),
            radius=jnp.where(restart, radius_r, radius),
            nu=jnp.where(restart, 2.0, nu),
            iterations=iterations,
            njev=st.njev + accept.astype(st.njev.dtype),
            restarts=st.restarts - restart.astype(st.restarts.dtype),
            status=jnp.where(restart, _status.RUNNING, status),
        )
        return advance(st, stepped, gtol_met)

    def finish(st: LMState) -> LMState:
        return _refine(st, both, options, base, lo, hi, args) if options.refine_steps else st

    return _Loop(start, step, finish)


def advance(state, stepped, gtol_met):
    """The state after a trial step: ``stepped``, except that a start meeting gtol
    stops without stepping and a start that has stopped keeps its state (its lane may
    step on, beside lanes that are still running). Any loop state with ``status``."""
    keep = (state.status != _status.RUNNING) | gtol_met
    new = jax.tree.map(lambda old, nw: jnp.where(keep, old, nw), state, stepped)
    return new._replace(
        status=jnp.where(
            state.status != _status.RUNNING,
            state.status,
            jnp.where(gtol_met, _status.GTOL, stepped.status),
        )
    )


def _refine(st: LMState, both, options: LMOptions, base, lo, hi, args) -> LMState:
    """Gauss-Newton refinement with Deuflhard's natural monotonicity test."""

    def correction(jac, r, u):
        spectrum, p = _spectrum(_free_columns(jac, r, u, lo, hi) / st.scale, r)
        step = _gauss_newton_step(spectrum, p, st.scale)
        return jnp.clip(u + step, lo, hi) - u

    def size(h):
        return jnp.linalg.norm(st.scale * h)

    converged = (st.status == _status.FTOL) | (st.status == _status.XTOL)
    converged = converged | (st.status == _status.GTOL)
    h0 = correction(st.jac, st.r, st.u)
    active0 = converged & (st.cost > 0) & (size(h0) > 0)

    def cond(carry):
        state, _, active, k = carry
        return active & (k < options.refine_steps) & (state.iterations < options.max_iterations)

    def body(carry):
        # ``active`` is tested again here so that a start that has finished stays
        # frozen when the refinement runs vmapped (the tests' lock-step reference).
        state, h, active, k = carry
        u_try = state.u + h
        r_try, j_try = both(u_try, base, args)
        h_try = correction(j_try, r_try, u_try)
        ok = active & _finite(r_try, j_try, h_try) & (size(h_try) <= _CONTRACTION * size(h))
        kept = state._replace(
            u=u_try,
            r=r_try,
            jac=j_try,
            cost=r_try @ r_try,
            njev=state.njev + 1,
        )
        state = jax.tree.map(lambda old, nw: jnp.where(ok, nw, old), state, kept)
        state = state._replace(iterations=state.iterations + active.astype(state.iterations.dtype))
        return state, jnp.where(ok, h_try, h), ok & (size(h_try) > 0), k + 1

    refined, *_ = jax.lax.while_loop(cond, body, (st, h0, active0, jnp.asarray(0)))
    return refined


def _at(tree, index):
    return jax.tree.map(lambda a: jax.lax.dynamic_index_in_dim(a, index, keepdims=False), tree)


def _set(tree, index, value):
    # A dynamic update slice, done in place in the loop (``.at[].set`` is a scatter).
    return jax.tree.map(
        lambda a, b: jax.lax.dynamic_update_index_in_dim(a, b, index, 0), tree, value
    )


def _scheduled(loop: _Loop, u0, lanes: int) -> LMResult:
    """Every start of ``u0`` (S, n) through ``loop``, ``min(lanes, S)`` at a time.

    The lanes step together (vmapped); a lane whose start stopped is refilled one
    lane at a time, outside the vmap: its start is finished (refined) into its slot
    of the output and the next pending start is started in the lane, so each start's
    initial Jacobian and refinement are paid once, by that start alone.
    """
    total = u0.shape[0]
    width = min(lanes, total)

    def zeros(count, fun):
        shapes = jax.eval_shape(fun, u0[0])
        return jax.tree.map(lambda a: jnp.zeros((count, *a.shape), a.dtype), shapes)

    # Every lane starts empty and every slot is written once, so the zeros never show.
    idle = zeros(width, loop.start)
    out = zeros(total, lambda u: _result(loop.finish(loop.start(u))))

    # carry: (lane states (L, ...), slot (L,), pending (), out (S, ...)); slot[k] is
    # the start lane k runs (``total``: none), pending the next start to hand out.

    def waiting(carry):
        state, slot, pending, _ = carry
        stopped = state.status != _status.RUNNING
        return jnp.where(slot < total, stopped, pending < total)

    def refill_one(carry):
        state, slot, pending, out = carry
        k = jnp.argmax(waiting(carry))
        lane = _at(state, k)
        out = jax.lax.cond(
            slot[k] < total,
            lambda out: _set(out, slot[k], _result(loop.finish(lane))),
            lambda out: out,
            out,
        )
        more = pending < total
        lane = jax.lax.cond(
            more, lambda: loop.start(u0[jnp.minimum(pending, total - 1)]), lambda: lane
        )
        state = _set(state, k, lane)
        slot = _set(slot, k, jnp.where(more, pending, total))
        return state, slot, pending + more, out

    def refill(carry):
        return jax.lax.while_loop(lambda c: jnp.any(waiting(c)), refill_one, carry)

    def body(carry):
        # Refill first, so the first iteration fills the empty lanes (one copy of the
        # refill in the compiled code); after the last start is stored, the lanes make
        # one more (frozen) step before the loop ends.
        carry = jax.lax.cond(jnp.any(waiting(carry)), refill, lambda c: c, carry)
        state, slot, pending, out = carry
        return jax.vmap(loop.step)(state), slot, pending, out

    def going(carry):
        _, slot, pending, _ = carry
        return jnp.any(slot < total) | (pending < total)

    carry = (idle, jnp.full(width, total), jnp.asarray(0), out)
    return jax.lax.while_loop(going, body, carry)[3]


def _result(st: LMState) -> LMResult:
    return LMResult(st.u, st.r, st.jac, st.cost, st.iterations, st.njev, st.status)


@lru_cache(maxsize=128)
def compiled_lm(residual: Callable, layout: Layout, options: LMOptions) -> Callable:
    """``run(u0 (S, n), base (P,), lo (n,), hi (n,), args) -> LMResult`` (compiled).

    Cached per residual function object, parameter layout and options; ``jax.jit``
    caches per input shape, so new data of the same shape reuses the compiled code.
    """

    def run(u0, base, lo, hi, args):
        return _scheduled(_loop(residual, layout, options, base, lo, hi, args), u0, options.lanes)

    return jax.jit(run)
