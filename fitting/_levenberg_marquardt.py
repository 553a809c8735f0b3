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
3. Damping (``damping_update``, a rule of ``_lm_rules.py``): ``"trust-region"``
   (default) is Moré's (1978) MINPACK scheme: ``lam`` is the root of
   ``||D v(lam)|| = radius`` (0 when the Gauss-Newton step fits inside), and the
   radius shrinks after a poor step and grows after a good one. ``"nielsen"`` and
   ``"marquardt"`` update ``lam`` directly.
4. Optional geodesic acceleration (Transtrum and Sethna 2012), the descent of
   ``_lm_rules.py``: the step is ``v + a/2`` with ``a`` from the second directional
   derivative of ``r`` along ``v``; a step with ``||D a|| > acceleration_ratio ||D v||``
   counts as failed.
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

Scheduling: the starts run a few at a time in vmapped lanes, each start's result
independent of the others (``_lm_lanes.py``). Each iteration of a start evaluates the
residual and Jacobian once, at the point its phase asks for (the start point, a trial
step or a refinement step), so the compiled loop holds the model and its Jacobian once:
compiling them is most of the time a first fit takes. No start is abandoned early for lagging
behind the others: the start that ends best can lag far behind after its first tens of
steps, so any such cut-off loses best optima.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import lru_cache

import jax
import jax.numpy as jnp

from seatfit.fitting._lm_lanes import LMResult, LMState, _Loop, _result, _scheduled, frozen
from seatfit.fitting._lm_linear import (
    _column_norms,
    _finite,
    _free_columns,
    _gauss_newton_step,
    _ratio,
    _spectrum,
    held_at_bound,
    residual_and_jacobian,
)
from seatfit.fitting._lm_options import LMOptions
from seatfit.fitting._lm_rules import DAMPING_RULES, DESCENTS, Trial
from seatfit.fitting._parameters import Layout, expand
from seatfit.results import _status

#: What other modules (``_trust_region.py``, the tests, the benchmarks) take from here.
__all__ = [
    "LMOptions",
    "LMResult",
    "LMState",
    "_Loop",
    "_column_norms",
    "_finite",
    "_gauss_newton_step",
    "_loop",
    "_ratio",
    "_result",
    "_scheduled",
    "_spectrum",
    "frozen",
    "compiled_lm",
    "held_at_bound",
    "residual_and_jacobian",
]

# MINPACK's acceptance threshold on the gain ratio: a step must achieve at least this
# fraction of the reduction its linear model predicts.
_ACCEPT_RATIO = 1e-4
# Deuflhard's restricted monotonicity test for a full step: the next Gauss-Newton
# correction must be at most 1 - 1/4 of the previous one.
_CONTRACTION = 0.75
# A restart is worth it only when the running-max scale of some column exceeds its
# current norm by this factor (the scaling has gone stale along the path).
_STALE_SCALE = 10.0


#: A start's phases: what its next evaluation is for (``LMState.phase``).
START, STEP, REFINE_FIRST, REFINE = 0, 1, 2, 3


def _loop(residual, layout, options: LMOptions, base, lo, hi, args) -> _Loop:
    # Every iteration of a start evaluates the residual and Jacobian once, at the point
    # its phase asks for: the start point (START), a trial step (STEP), or a
    # refinement step (REFINE_FIRST from the converged point, REFINE from the last
    # refinement step). The compiled loop therefore holds one copy of the model and its
    # Jacobian. The linear algebra (one QR and SVD) comes first and serves every phase:
    # the trial step of STEP and the Gauss-Newton correction of the refinement.
    both = residual_and_jacobian(residual, layout, options.jacobian)
    log = jnp.asarray(layout.log_free, dtype=bool)

    def r_of_u(u):
        return residual(expand(layout, u, base), *args)

    # The step's rules, chosen once: the loop below is the same for every rule.
    rule = DAMPING_RULES[options.damping_update]
    descent = DESCENTS[options.acceleration](r_of_u, options.acceleration_ratio)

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

    def init(u0) -> LMState:
        u0 = jnp.clip(u0, lo, hi)
        r, jac = jax.eval_shape(both, u0, base, args)
        r, jac = jnp.zeros(r.shape, r.dtype), jnp.zeros(jac.shape, jac.dtype)
        zero = jnp.asarray(0.0)
        return LMState(
            u=u0,
            r=r,
            jac=jac,
            cost=zero,
            scale=jnp.ones_like(u0),
            damping=zero,
            radius=zero,
            nu=jnp.asarray(2.0),
            iterations=jnp.asarray(0),
            njev=jnp.asarray(0),
            restarts=jnp.asarray(options.restarts),
            status=jnp.asarray(_status.RUNNING),
            phase=jnp.asarray(START),
            stopped=jnp.asarray(_status.RUNNING),
            correction=jnp.zeros_like(u0),
            refined=jnp.asarray(0),
            kept_u=u0,
            kept_r=r,
            kept_jac=jac,
            kept_cost=zero,
        )

    def started(st: LMState, r0, j0) -> LMState:
        # The start point evaluated: scaling, damping and radius from its Jacobian.
        cost0 = r0 @ r0
        scale0, damping0, radius0 = fresh(j0, st.u, jnp.ones_like(st.u))
        status0 = jnp.where(
            ~_finite(r0, j0), _status.NOT_FINITE, jnp.where(cost0 == 0, _status.FTOL, 0)
        )
        return st._replace(
            r=r0,
            jac=j0,
            cost=cost0,
            scale=scale0,
            damping=damping0,
            radius=radius0,
            njev=jnp.asarray(1),
            status=status0,
            phase=jnp.asarray(STEP),
        )

    def stepped(st: LMState, plan, r_try, j_try) -> LMState:
        # The trial point evaluated: accept or reject, update the damping, test the
        # stopping rules, restart on a stale scaling.
        lam, v, h, jh, predicted, accel_ok = plan
        u_try = st.u + h
        cost_try = r_try @ r_try
        finite = _finite(r_try, j_try)
        actual = jnp.where(finite, 1.0 - cost_try / st.cost, -jnp.inf)
        rho = jnp.where((predicted > 0) & accel_ok, actual / predicted, -jnp.inf)
        accept = finite & (rho > _ACCEPT_RATIO)
        step_norm = jnp.linalg.norm(st.scale * h)

        trial = Trial(lam, v, jh, actual, rho, accept, finite, cost_try, step_norm)
        damping, radius, nu = rule.update(st, trial)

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
        return st._replace(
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

    def converged(st: LMState) -> LMState:
        # The LM steps stopped: a converged start is refined (``options.refine_steps``
        # Gauss-Newton steps, below), any other stops here.
        code = st.status
        refine = ((code == _status.FTOL) | (code == _status.XTOL) | (code == _status.GTOL)) & (
            options.refine_steps > 0
        )
        return st._replace(
            status=jnp.where(refine, _status.RUNNING, code),
            stopped=code,
            phase=jnp.where(refine, REFINE_FIRST, st.phase),
        )

    def refinement(st: LMState, gauss_newton):
        # Deuflhard's restricted monotonicity test for the point the last refinement
        # step reached (REFINE): kept while the next Gauss-Newton correction is at
        # most _CONTRACTION of the step that led to it. From the converged point
        # (REFINE_FIRST) the first step is taken when it is not zero.
        def size(h):
            return jnp.linalg.norm(st.scale * h)

        first = st.phase == REFINE_FIRST
        h_next = jnp.clip(st.u + gauss_newton, lo, hi) - st.u
        contracts = _finite(st.r, st.jac, h_next) & (
            size(h_next) <= _CONTRACTION * size(st.correction)
        )
        ok = first | contracts
        # A point not kept: back to the last one kept, which ends the refinement.
        here = st._replace(
            iterations=st.iterations + (~first).astype(st.iterations.dtype),
            njev=st.njev + (~first & ok).astype(st.njev.dtype),
            refined=st.refined + (~first).astype(st.refined.dtype),
        )
        back = here._replace(u=st.kept_u, r=st.kept_r, jac=st.kept_jac, cost=st.kept_cost)
        here = jax.tree.map(lambda a, b: jnp.where(ok, a, b), here, back)
        go = (
            ok
            & (size(h_next) > 0)
            & (here.cost > 0)
            & (here.refined < options.refine_steps)
            & (here.iterations < options.max_iterations)
        )
        here = here._replace(
            kept_u=here.u,
            kept_r=here.r,
            kept_jac=here.jac,
            kept_cost=here.cost,
            correction=h_next,
            phase=jnp.asarray(REFINE),
            status=jnp.where(go, _status.RUNNING, st.stopped),
        )
        return here, go, here.u + h_next

    def iterate(st: LMState) -> LMState:
        # The linear algebra at the current point; parameters held at a bound by the
        # gradient take no part in the step.
        jac = _free_columns(st.jac, st.r, st.u, lo, hi)
        scaled = jac / st.scale
        spectrum, p = _spectrum(scaled, st.r)
        norms = _column_norms(jac)
        cosines = jnp.where(norms > 0, jnp.abs(jac.T @ st.r) / (norms * jnp.sqrt(st.cost)), 0.0)
        gtol_met = (st.phase == STEP) & (jnp.max(cosines, initial=0.0) <= options.gtol)

        lam = rule.damping(st, spectrum, p)
        v, h, accel_ok = descent(st, spectrum, p, scaled, lam)
        u_try = jnp.clip(st.u + h, lo, hi)
        h = u_try - st.u
        jh = jac @ h
        predicted = -(2.0 * (st.r @ jh) + jh @ jh) / st.cost

        # A start meeting gtol stops without stepping and goes on to the refinement.
        at_gtol = converged(st._replace(status=jnp.asarray(_status.GTOL)))
        st_ = jax.tree.map(lambda a, b: jnp.where(gtol_met, a, b), at_gtol, st)
        refining = (st_.phase == REFINE_FIRST) | (st_.phase == REFINE)
        refined, go, u_refine = refinement(st_, _gauss_newton_step(spectrum, p, st.scale))

        u_eval = jnp.where(st_.phase == STEP, u_try, jnp.where(refining & go, u_refine, st.u))
        r_new, j_new = both(u_eval, base, args)

        after_start = started(st, r_new, j_new)
        after_step = converged(stepped(st, (lam, v, h, jh, predicted, accel_ok), r_new, j_new))
        after_refine = jax.tree.map(
            lambda a, b: jnp.where(go, a, b),
            refined._replace(u=u_refine, r=r_new, jac=j_new, cost=r_new @ r_new),
            refined,
        )
        # gtol without a refinement (refine_steps 0): stopped where it is.
        after_step = jax.tree.map(lambda a, b: jnp.where(gtol_met, a, b), st_, after_step)
        new = jax.tree.map(
            lambda s0, s1, s2: jnp.where(st.phase == START, s0, jnp.where(refining, s2, s1)),
            after_start,
            after_step,
            after_refine,
        )
        return frozen(st, new)

    return _Loop(init, iterate)


@lru_cache(maxsize=128)
def compiled_lm(residual: Callable, layout: Layout, options: LMOptions) -> Callable:
    """``run(u0 (S, n), base (P,), lo (n,), hi (n,), args) -> LMResult`` (compiled).

    Cached per residual function object, parameter layout and options; ``jax.jit``
    caches per input shape, so new data of the same shape reuses the compiled code.
    """

    def run(u0, base, lo, hi, args):
        return _scheduled(_loop(residual, layout, options, base, lo, hi, args), u0, options.lanes)

    return jax.jit(run)
