"""The ``secant`` method: trust-region steps on ``J^T J + S`` with the structured secant
update of Dennis, Gay and Welsch (``fitting/_curvature.py``)."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
import pytest
import scipy.optimize

from seatfit import FitError
from seatfit.fitting import LMOptions, Parameter, Parameters, fit, minimize, rank
from seatfit.fitting._curvature import secant
from seatfit.results import _status


def update_of_secant():
    def never(*_):
        raise AssertionError("the update does not evaluate the model")

    return secant(never, jnp.zeros(3, bool), None, ()).update


def test_the_update_meets_the_secant_condition_and_stays_symmetric():
    rng = np.random.default_rng(3)
    n, m = 4, 9
    a = rng.standard_normal((n, n))
    carried = jnp.asarray(a + a.T)
    jac, jac_new = (jnp.asarray(rng.standard_normal((m, n))) for _ in range(2))
    r, r_new = (jnp.asarray(rng.standard_normal(m)) for _ in range(2))
    s = jnp.asarray(rng.standard_normal(n))
    y = jac_new.T @ r_new - jac.T @ r
    if float(y @ s) <= 0:  # the update needs s.y > 0; flip the new residual's sign
        r_new = -r_new
        y = jac_new.T @ r_new - jac.T @ r
    assert float(y @ s) > 0
    updated = update_of_secant()(carried, None, s, (r, jac), (r_new, jac_new))
    y_sharp = (jac_new - jac).T @ r_new
    # S+ s = y# exactly in exact arithmetic (whatever the sizing of S); in float64 the
    # rank-two terms cancel to a few ulps of the largest term, here of order 10.
    np.testing.assert_allclose(np.asarray(updated @ s), np.asarray(y_sharp), atol=1e-12)
    np.testing.assert_array_equal(np.asarray(updated), np.asarray(updated).T)


def test_the_update_is_skipped_where_the_cost_is_not_convex_along_the_step():
    n = 3
    carried = jnp.eye(n)
    jac = jnp.eye(n)
    r = jnp.ones(n)
    s = jnp.ones(n)
    # y = J^T r+ - J^T r = -2 (1, 1, 1): s.y < 0.
    kept = update_of_secant()(carried, None, s, (r, jac), (-r, jac))
    np.testing.assert_array_equal(np.asarray(kept), np.eye(n))


T = np.array([1.0, 2.0, 3.0])
# y_3 = -1 cannot be met by exp(3 x) > 0: the residual at the optimum is large
# (cost 13.95), where Gauss-Newton's J^T J misses most of the curvature.
Y = np.array([2.0, 4.0, -1.0])


def exponential(values, t, y):
    return jnp.exp(t * values[0]) - y


def optimum() -> float:
    """x* from the root of dF/dx (brentq, to full precision), F = sum (e^(t x) - y)^2."""
    return scipy.optimize.brentq(
        lambda x: np.sum((np.exp(T * x) - Y) * T * np.exp(T * x)), -1.0, 1.0, xtol=1e-15
    )


def test_secant_steps_converge_on_a_large_residual_problem_in_fewer_steps_than_lm():
    options = LMOptions(max_iterations=500, ftol=1e-15, xtol=1e-15, gtol=1e-15)
    parameters = Parameters((Parameter("x", 1.0),))
    args = (jnp.asarray(T), jnp.asarray(Y))
    runs = {
        m: minimize(exponential, parameters, method=m, args=args, options=options)
        for m in ("lm", "secant")
    }
    x_star = optimum()
    cost_star = float(np.sum((np.exp(T * x_star) - Y) ** 2))
    secant_run = runs["secant"]
    assert secant_run.status in _status.CONVERGED and secant_run.method == "secant"
    # ftol 1e-15 leaves the cost within ~1e-15 relative of its minimum, and so x
    # within about sqrt(2e-15 F / F'') ~ 1e-7 of x* (F'' ~ 40 here).
    assert secant_run.values["x"] == pytest.approx(x_star, abs=1e-6)
    assert secant_run.cost <= cost_star * (1 + 1e-12)
    # Gauss-Newton steps converge linearly at a rate set by the missing curvature;
    # with S built up by the secant update the convergence is superlinear.
    assert runs["lm"].status in _status.CONVERGED
    assert secant_run.iterations < runs["lm"].iterations


def test_at_an_exact_solution_the_secant_method_stops_converged_as_lm_does():
    # y = 2^t: x* = ln 2 with a zero residual. Near it the steps are rounding-level and
    # some are rejected; the trust-region loop tested xtol on accepted steps only, so
    # it shrank the radius until NO_PROGRESS where LM says XTOL.
    options = LMOptions(max_iterations=500, ftol=1e-15, xtol=1e-15, gtol=1e-15)
    parameters = Parameters((Parameter("x", 1.0),))
    args = (jnp.asarray(T), jnp.asarray(2.0**T))
    for method in ("lm", "secant"):
        run = minimize(exponential, parameters, method=method, args=args, options=options)
        assert run.status in _status.CONVERGED, (method, run.status)
        # Converged to the double nearest ln 2 or a neighbour: the cost's rounding
        # floor (residuals of order 8 * 1e-16) hides x's last bits.
        assert run.values["x"] == pytest.approx(np.log(2.0), abs=1e-14), method


def test_a_fit_by_the_secant_method_reaches_the_optimum_of_a_one_basin_problem():
    # 2dof on its own synthetic curve: one basin, which every LM start reaches.
    by_lm = fit("2dof", "synthetic_2dof", starts=8, seed=0)
    by_secant = fit("2dof", "synthetic_2dof", starts=8, seed=0, method="secant")
    assert by_secant.method == "secant" and by_secant.success
    assert by_secant.multistart.confirmed
    best_lm = float(np.min(by_lm.multistart.cost))
    # Both search the same design; the one basin's cost agrees to the search's 1e-6.
    assert float(np.min(by_secant.multistart.cost)) == pytest.approx(best_lm, rel=1e-6)


@pytest.mark.parametrize(
    "call",
    [
        lambda: fit("2dof", "synthetic_2dof", method="newton"),
        lambda: rank("synthetic_2dof", models=("2dof",), method="newton"),
    ],
)
def test_an_unknown_method_is_refused_with_the_choices(call):
    # Before: fit and rank reached the search's dispatch and raised a bare KeyError.
    with pytest.raises(FitError, match="unknown method 'newton'") as error:
        call()
    assert "lm, secant, lmfit, scipy, de" in str(error.value)
