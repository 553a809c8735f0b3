"""Lane scheduling of the LM engine: a start's result is its own.

``compiled_lm`` runs the starts ``lanes`` at a time; a lane takes the next pending start
when its start stops. The reference is the engine without scheduling, built from the
same per-start pieces (one start's initial state and its iteration): every start in
one vmapped loop that runs until the slowest start stops (the engine before lanes).

XLA's reduction order can depend on the batch width the code is compiled for (the
number of lanes), so a start's arithmetic is bit-for-bit the same only between runs of
the same width; across widths it may differ by rounding, which a well-posed problem
does not amplify.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from seatfit import FitError
from seatfit.benchmarks._problems import bench_problem
from seatfit.fitting import LMOptions, Parameter, Parameters, minimize
from seatfit.fitting._levenberg_marquardt import LMResult, _loop, _result, compiled_lm
from seatfit.fitting._minimize import PROGRESS_CHUNK
from seatfit.fitting._trust_region import compiled_trust_region
from seatfit.results._status import FTOL, NOT_FINITE, RUNNING

EPS = float(np.finfo(np.float64).eps)


@dataclasses.dataclass(frozen=True)
class Case:
    residual: object
    parameters: Parameters
    starts: np.ndarray  # (S, n) internal
    args: tuple

    def run(self, options: LMOptions, starts=None) -> LMResult:
        lo, hi = self.parameters.internal_bounds()
        run = compiled_lm(self.residual, self.parameters.layout, options)
        u0 = self.starts if starts is None else starts
        return jax.tree.map(np.asarray, run(u0, self.parameters.base_values(), lo, hi, self.args))

    def lockstep(self, options: LMOptions) -> LMResult:
        """Every start in one vmapped loop, until the last one stops."""
        lo, hi = self.parameters.internal_bounds()
        base = self.parameters.base_values()

        @jax.jit
        def run(u0, args):
            def one(u):
                loop = _loop(self.residual, self.parameters.layout, options, base, lo, hi, args)
                final = jax.lax.while_loop(
                    lambda st: st.status == RUNNING, loop.iterate, loop.init(u)
                )
                return _result(final)

            return jax.vmap(one)(u0)

        return jax.tree.map(np.asarray, run(self.starts, self.args))


# NIST StRD Lanczos3-like: three exponentials, data rounded to 5 digits (ill-conditioned).
X = np.round(np.arange(24) * 0.05, 2)
Y = np.round(0.0951 * np.exp(-X) + 0.8607 * np.exp(-3 * X) + 1.5576 * np.exp(-5 * X), 5)


def lanczos(b, x, y):
    return b[0] * jnp.exp(-b[1] * x) + b[2] * jnp.exp(-b[3] * x) + b[4] * jnp.exp(-b[5] * x) - y


def sqrt_model(values, x, y):
    """``sqrt(p) x - y``: NaN for p < 0."""
    return jnp.sqrt(values[0]) * x - y


@pytest.fixture(scope="module")
def lanczos_case() -> Case:
    parameters = Parameters(
        tuple(
            Parameter(n, v) for n, v in zip("abcdef", (1.2, 0.3, 5.6, 5.5, 6.5, 7.6), strict=True)
        )
    )
    spread = np.exp(0.3 * np.random.default_rng(1).standard_normal((7, 6)))
    starts = parameters.to_internal() * spread
    return Case(lanczos, parameters, starts, (jnp.asarray(X), jnp.asarray(Y)))


@pytest.fixture(scope="module")
def seat_case() -> Case:
    problem = bench_problem("2dof", 40)
    lo, hi = problem.parameters.internal_bounds()
    starts = np.clip(problem.starts(7), lo, hi)
    return Case(
        problem.problem.residual_function,
        problem.parameters,
        starts,
        problem.problem.residual_args,
    )


@pytest.fixture(scope="module")
def instant_case() -> Case:
    # y = 2 x exactly: p = 4 fits with a residual of exactly 0 (FTOL before any step),
    # p < 0 gives NaN (NOT_FINITE); the others need steps.
    x = jnp.linspace(1.0, 2.0, 10)
    starts = np.array([[0.5], [-1.0], [4.0], [9.0], [-2.0], [4.0], [1.0]])
    return Case(sqrt_model, Parameters((Parameter("p", 1.0),)), starts, (x, 2.0 * x))


def assert_same(result: LMResult, reference: LMResult, index=slice(None)):
    for name in LMResult._fields:
        np.testing.assert_array_equal(getattr(result, name), getattr(reference, name)[index], name)


@pytest.mark.parametrize("case_name", ["lanczos_case", "seat_case", "instant_case"])
@pytest.mark.parametrize("width", [1, 3])
def test_a_start_gets_the_same_bits_whatever_it_is_scheduled_with(case_name, width, request):
    # 7 starts in `width` lanes: lanes are reused (7 is no multiple of 3). The same
    # starts in reverse order, and in groups of `width` with more lanes than starts
    # (no reuse; width 1 is one start per call), run the same compiled width.
    case = request.getfixturevalue(case_name)
    options = LMOptions(lanes=width)
    scheduled = case.run(options)
    backwards = case.run(options, case.starts[::-1])
    assert_same(jax.tree.map(lambda a: a[::-1], backwards), scheduled)
    for first in range(0, len(case.starts) - width + 1, width):
        group = slice(first, first + width)
        assert_same(case.run(LMOptions(lanes=8), case.starts[group]), scheduled, group)
    assert np.all(scheduled.status != RUNNING)


def test_starts_that_stop_before_any_step_keep_their_start_state(instant_case):
    result = instant_case.run(LMOptions(lanes=2))
    lo, hi = instant_case.parameters.internal_bounds()
    start = np.clip(instant_case.starts, lo, hi)
    exact, nan = start[:, 0] == 4.0, start[:, 0] < 0
    np.testing.assert_array_equal(result.status[exact], FTOL)
    np.testing.assert_array_equal(result.cost[exact], 0.0)
    np.testing.assert_array_equal(result.status[nan], NOT_FINITE)
    for stopped in (exact, nan):
        np.testing.assert_array_equal(result.iterations[stopped], 0)
        np.testing.assert_array_equal(result.njev[stopped], 1)
        np.testing.assert_array_equal(result.u[stopped], start[stopped])
    # The others reach p = 4 (residual ~ rounding of 2x), with steps.
    moving = ~(exact | nan)
    assert np.all(result.iterations[moving] > 0)
    np.testing.assert_allclose(result.u[moving, 0], 4.0, rtol=1e-12)


@pytest.mark.parametrize("case_name", ["lanczos_case", "seat_case"])
def test_lanes_reach_the_lock_step_result_of_every_start(case_name, request):
    # Against every start in one batch of 7 (another width): the same stopping reason
    # and, after refinement, the same point to rounding. The Gauss-Newton refinement
    # ends where the correction stops contracting, at the rounding level of u; the
    # cost is a sum of N squares, whose summation order alone moves it by ~N eps.
    case = request.getfixturevalue(case_name)
    options = LMOptions(lanes=3)
    result, reference = case.run(options), case.lockstep(options)
    np.testing.assert_array_equal(result.status, reference.status)
    np.testing.assert_allclose(result.u, reference.u, rtol=1e-12)
    n_residuals = reference.r.shape[1]
    np.testing.assert_allclose(result.cost, reference.cost, rtol=4 * n_residuals * EPS)


def test_progress_chunks_reach_the_same_results_and_report_every_start(lanczos_case):
    # 5 starts in one chunk of PROGRESS_CHUNK (the rest NaN padding, which stops at
    # once) against one call without progress: the same runs, to rounding.
    parameters = lanczos_case.parameters
    starts = parameters.free_physical(lanczos_case.starts[:5])
    reports = []

    def fit(progress=None):
        return minimize(
            lanczos, parameters, starts=starts, args=lanczos_case.args, progress=progress
        )

    chunked, whole = fit(lambda done, total: reports.append((done, total))), fit()
    assert 5 < PROGRESS_CHUNK and reports == [(5, 5)]
    np.testing.assert_array_equal(chunked.runs.status, whole.runs.status)
    np.testing.assert_allclose(chunked.runs.final, whole.runs.final, rtol=1e-12)


@pytest.mark.parametrize("curvature", ["secant", "exact"])
def test_a_count_runs_the_first_starts_only(seat_case, curvature):
    # One compiled shape of 7 slots running 3 starts (the polish's calls of any number
    # of points): those 3 get the bits of a call of only them in as many lanes (2),
    # the other slots are not run (no iteration, no evaluation: zeros).
    p = seat_case.parameters
    lo, hi = p.internal_bounds()
    options = LMOptions(lanes=2, max_iterations=200)
    run = compiled_trust_region(seat_case.residual, p.layout, options, curvature)
    call = (p.base_values(), lo, hi, seat_case.args)
    some = jax.tree.map(np.asarray, run(seat_case.starts, *call, 3))
    alone = jax.tree.map(np.asarray, run(seat_case.starts[:3], *call))
    assert np.all(alone.iterations > 0)
    for name in LMResult._fields:
        np.testing.assert_array_equal(getattr(some, name)[:3], getattr(alone, name), name)
        np.testing.assert_array_equal(getattr(some, name)[3:], 0, name)


def test_lane_count_is_validated():
    with pytest.raises(FitError, match="lanes"):
        LMOptions(lanes=0)
