"""The JAX Levenberg-Marquardt engine through ``minimize``: bounds, transforms, ties,
fixed parameters, per-start state under vmap, failure statuses and options."""

from __future__ import annotations

import math

import jax.numpy as jnp
import numpy as np
import pytest

from seatfit import FitError
from seatfit.fitting import LMOptions, Parameter, Parameters, minimize
from seatfit.results._status import CONVERGED, MAX_ITERATIONS, NOT_FINITE

# y = A exp(-k t) + c, sampled at 40 times with seeded noise of 0.01.
TIME_S = np.linspace(0.0, 4.0, 40)
TRUE = {"A": 2.0, "k": 1.2, "c": 0.5}
NOISE = 0.01 * np.random.default_rng(7).standard_normal(TIME_S.size)
DATA = TRUE["A"] * np.exp(-TRUE["k"] * TIME_S) + TRUE["c"] + NOISE
ARGS = (jnp.asarray(TIME_S), jnp.asarray(DATA))


def decay(values, t, y):
    """Residual (model - data) of ``A exp(-k t) + c``; values = (A, k, c)."""
    return values[0] * jnp.exp(-values[1] * t) + values[2] - y


def decay_parameters(**changes) -> Parameters:
    spec = {"A": {"value": 1.0}, "k": {"value": 0.5}, "c": {"value": 0.0}}
    for name, fields in changes.items():
        spec[name] = {**spec[name], **fields}
    return Parameters(tuple(Parameter(name, **fields) for name, fields in spec.items()))


@pytest.fixture(scope="module")
def free_fit():
    return minimize(decay, decay_parameters(), args=ARGS)


def test_free_fit_converges_with_consistent_uncertainty(free_fit):
    m = free_fit
    assert m.success and m.status in CONVERGED and m.method == "lm"
    # The noise is 0.01 and the problem is well posed: the estimates lie within 5
    # standard errors of the truth (a 5-sigma miss would be a 1-in-a-million event).
    for name, truth in TRUE.items():
        p = m.parameters[name]
        assert abs(p.value - truth) < 5 * p.stderr
        assert 0 < p.stderr < 0.1
    assert m.cost == pytest.approx(float(m.residual @ m.residual), rel=1e-12)
    # The residual standard deviation estimates the noise level: RSS/(N - 3) is a
    # chi-square/37 variable times 1e-4, within 0.5-1.5 x 1e-4 with near certainty.
    assert 0.5e-4 < m.cost / (TIME_S.size - 3) < 1.5e-4
    np.testing.assert_allclose(np.diag(m.correlation), 1.0, rtol=1e-12)
    assert m.jacobian.shape == (TIME_S.size, 3) and m.covariance.shape == (3, 3)


def test_fixed_parameter_does_not_move(free_fit):
    m = minimize(decay, decay_parameters(c={"value": 0.3, "vary": False}), args=ARGS)
    assert m.success
    assert m.values["c"] == 0.3 and m.parameters["c"].value == 0.3
    assert m.parameters["c"].stderr is None
    assert m.runs.final.shape == (1, 2) and m.internal.shape == (2,)
    # Holding c wrong costs fit quality.
    assert m.cost > free_fit.cost


def test_tied_parameter_follows_its_master():
    # Data where c = 0.25 * A exactly; c tied to A with that ratio.
    y = 2.0 * np.exp(-1.2 * TIME_S) + 0.5 + NOISE
    parameters = decay_parameters(c={"tie": "A", "ratio": 0.25})
    m = minimize(decay, parameters, args=(ARGS[0], jnp.asarray(y)))
    assert m.success and m.runs.final.shape == (1, 2)
    assert m.values["c"] == 0.25 * m.values["A"]
    # Delta method through the tie: stderr(c) = ratio * stderr(A).
    assert m.parameters["c"].stderr == pytest.approx(0.25 * m.parameters["A"].stderr, rel=1e-12)
    assert abs(m.values["A"] - 2.0) < 5 * m.parameters["A"].stderr


def test_bounds_are_respected_and_the_best_run_stops_on_the_active_bound(free_fit):
    # The free optimum has k = 1.2; an upper bound at 0.8 must be active.
    parameters = decay_parameters(k={"upper": 0.8, "lower": 0.1})
    starts = np.array([[1.0, 0.5, 0.0], [3.0, 0.1, 1.0], [0.5, 0.8, -1.0]])
    m = minimize(decay, parameters, starts=starts, args=ARGS)
    assert m.success
    assert m.values["k"] == 0.8
    assert np.all(m.runs.final[:, 1] <= 0.8) and np.all(m.runs.final[:, 1] >= 0.1)
    assert m.cost > free_fit.cost


def test_log_transform_reaches_the_same_optimum_with_delta_method_errors(free_fit):
    m = minimize(decay, decay_parameters(k={"transform": "log", "lower": 0.0}), args=ARGS)
    assert m.success
    assert m.internal[1] == pytest.approx(math.log(m.values["k"]), rel=1e-15)
    # The optimum does not depend on the coordinates; the optimisers stop within
    # about 1e-10 relative of it (xtol 1e-12 plus the Gauss-Newton refinement).
    for name in TRUE:
        assert m.values[name] == pytest.approx(free_fit.values[name], rel=1e-8)
    # Physical stderr = value * internal stderr (delta method) and, at the same
    # optimum, equals the stderr of the untransformed fit.
    stderr_k = m.values["k"] * math.sqrt(m.covariance[1, 1])
    assert m.parameters["k"].stderr == pytest.approx(stderr_k, rel=1e-12)
    assert m.parameters["k"].stderr == pytest.approx(free_fit.parameters["k"].stderr, rel=1e-6)


STARTS = {
    "near": [2.0, 1.2, 0.5],
    "far": [0.2, 4.0, -2.0],
    "other": [10.0, 0.05, 3.0],
}


@pytest.fixture(scope="module")
def batches():
    def run(*keys):
        return minimize(
            decay, decay_parameters(), starts=np.array([STARTS[k] for k in keys]), args=ARGS
        )

    return {keys: run(*keys) for keys in [("near", "far"), ("near", "other"), ("far", "near")]}


def test_each_start_keeps_its_own_iteration_count_and_result_under_vmap(batches):
    near_far, near_other, far_near = (
        batches[("near", "far")],
        batches[("near", "other")],
        batches[("far", "near")],
    )
    # A start's result does not depend on what it is batched with.
    assert near_far.runs.iterations[0] == near_other.runs.iterations[0]
    assert near_far.runs.iterations[0] == far_near.runs.iterations[1]
    assert near_far.runs.iterations[1] == far_near.runs.iterations[0]
    np.testing.assert_array_equal(near_far.runs.final[0], near_other.runs.final[0])
    # A start at the truth needs fewer steps than one far away.
    assert near_far.runs.iterations[0] < near_far.runs.iterations[1]
    assert near_far.runs.iterations[0] < near_other.runs.iterations[1]
    assert np.all(np.isin(near_far.runs.status, CONVERGED))
    assert near_far.runs.fraction_at_best(1e-9) == 1.0


def test_iteration_count_is_the_number_of_steps_needed():
    # Without restarts and refinement every iteration is a trial step of the main loop:
    # one step fewer than the far start needed must leave it unconverged, and must not
    # change the near start, which stops earlier in the same vmapped loop.
    starts = np.array([STARTS["near"], STARTS["far"]])

    def run(**changes):
        options = LMOptions(restarts=0, refine_steps=0, **changes)
        return minimize(decay, decay_parameters(), starts=starts, args=ARGS, options=options)

    full = run()
    needed = int(full.runs.iterations[1])
    assert full.runs.iterations[0] < needed - 1
    short = run(max_iterations=needed - 1)
    assert short.runs.status[1] == MAX_ITERATIONS
    assert short.runs.iterations[1] == needed - 1
    assert short.runs.iterations[0] == full.runs.iterations[0]
    assert short.runs.status[0] == full.runs.status[0]
    np.testing.assert_array_equal(short.runs.final[0], full.runs.final[0])
    assert "maximum number of iterations" in short.runs.message(MAX_ITERATIONS)


def test_max_iterations_gives_a_status_and_no_success():
    m = minimize(
        decay,
        decay_parameters(),
        starts=np.array([STARTS["far"]]),
        args=ARGS,
        options=LMOptions(max_iterations=2),
    )
    assert not m.success and m.status == MAX_ITERATIONS and m.iterations == 2
    assert "maximum number of iterations" in m.message


def sqrt_model(values, x, y):
    """Residual of ``sqrt(p) x`` (NaN for p < 0)."""
    return jnp.sqrt(values[0]) * x - y


X = jnp.linspace(1.0, 2.0, 10)
Y = 0.1 * X


def test_non_finite_residual_at_a_start_is_a_status_not_a_crash():
    parameters = Parameters((Parameter("p", 4.0),))
    m = minimize(sqrt_model, parameters, starts=np.array([[-1.0], [4.0]]), args=(X, Y))
    assert m.runs.status[0] == NOT_FINITE
    assert "not finite" in m.runs.message(NOT_FINITE)
    # The finite start wins; its trial steps into p < 0 (NaN) were rejected.
    assert m.success and m.values["p"] == pytest.approx(0.01, rel=1e-10)
    assert m.runs.fraction_at_best() == 0.5


def test_no_finite_start_at_all_is_a_failed_result_not_a_crash():
    m = minimize(sqrt_model, Parameters((Parameter("p", -1.0),)), args=(X, Y))
    assert not m.success and m.status == NOT_FINITE and "not finite" in m.message
    assert not np.isfinite(m.parameters["p"].stderr)


@pytest.mark.parametrize(
    "options",
    [
        LMOptions(damping_update="nielsen"),
        LMOptions(damping_update="marquardt"),
        LMOptions(acceleration="geodesic"),
        LMOptions(jacobian="reverse"),
    ],
    ids=["nielsen", "marquardt", "geodesic", "jacrev"],
)
def test_every_option_reaches_the_same_optimum(options, free_fit):
    m = minimize(decay, decay_parameters(), args=ARGS, options=options)
    assert m.success, m.message
    for name in TRUE:
        assert m.values[name] == pytest.approx(free_fit.values[name], rel=1e-8)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"max_iterations": 0}, "max_iterations"),
        ({"ftol": -1.0}, "ftol"),
        ({"xtol": 1.0}, "xtol"),
        ({"initial_radius": 0.0}, "initial_radius"),
        ({"damping_update": "fast"}, "damping_update"),
        ({"acceleration": "yes"}, "acceleration"),
        ({"jacobian": "central"}, "jacobian"),
        ({"restarts": -1}, "restarts"),
    ],
)
def test_invalid_options_raise_fit_errors(changes, message):
    with pytest.raises(FitError, match=message):
        LMOptions(**changes)
