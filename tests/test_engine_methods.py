"""The other methods behind ``minimize`` (lmfit, scipy, de), start designs and the
interface's own errors. (Agreement of lm, lmfit and scipy on a NIST problem is in
test_nist_strd.py.)"""

from __future__ import annotations

import math

import jax.numpy as jnp
import lmfit
import numpy as np
import pytest
import scipy.stats

from seatfit import FitError
from seatfit.fitting import Parameter, Parameters, minimize, sobol_starts

# y = a sin(w t) + noise 0.02 over 0-10 s: the cost has local minima in w.
TIME_S = np.linspace(0.0, 10.0, 80)
SINE = 1.5 * np.sin(3.3 * TIME_S) + 0.02 * np.random.default_rng(11).standard_normal(80)
SINE_ARGS = (jnp.asarray(TIME_S), jnp.asarray(SINE))


def sine(values, t, y):
    """Residual of ``a sin(w t)``; values = (a, w in rad/s)."""
    return values[0] * jnp.sin(values[1] * t) - y


def sine_parameters(w=1.0) -> Parameters:
    return Parameters(
        (
            Parameter("a", 1.0, lower=0.1, upper=5.0),
            Parameter("w", w, lower=0.5, upper=6.0, transform="log", unit="rad/s"),
        )
    )


def test_lmfit_result_is_kept_and_fit_report_works_on_it():
    m = minimize(sine, sine_parameters(w=3.2), method="lmfit", args=SINE_ARGS)
    assert isinstance(m.native, lmfit.minimizer.MinimizerResult)
    assert m.success and m.method == "lmfit"
    report = lmfit.fit_report(m.native)
    assert "[[Variables]]" in report and "a:" in report and "w:" in report
    # lmfit fitted the physical values; its own standard errors agree with seatfit's
    # delta-method ones to the accuracy of its finite-precision stopping rules.
    assert m.native.params["w"].value == pytest.approx(m.values["w"], rel=1e-9)
    assert m.native.params["w"].stderr == pytest.approx(m.parameters["w"].stderr, rel=1e-4)


def test_scipy_respects_bounds_and_agrees_with_lm_on_an_active_bound():
    # w capped at 3.0 below its optimum 3.3: the bound is active for both methods.
    parameters = sine_parameters(w=2.9).replace("w", upper=3.0)
    lm = minimize(sine, parameters, args=SINE_ARGS)
    sp = minimize(sine, parameters, method="scipy", args=SINE_ARGS)
    assert sp.method == "scipy"
    for m in (lm, sp):
        assert m.parameters["w"].value <= 3.0
        assert m.parameters["w"].value == pytest.approx(3.0, rel=1e-12)
    assert sp.values["a"] == pytest.approx(lm.values["a"], rel=1e-8)
    assert sp.cost == pytest.approx(lm.cost, rel=1e-10)


def test_de_finds_the_global_minimum_that_lm_misses_from_a_poor_start():
    local = minimize(sine, sine_parameters(w=1.0), args=SINE_ARGS)
    found = minimize(sine, sine_parameters(w=1.0), method="de", args=SINE_ARGS, seed=3)
    again = minimize(sine, sine_parameters(w=1.0), method="de", args=SINE_ARGS, seed=3)
    assert found.success and found.method == "de"
    # From w = 1 rad/s lm stops in a local minimum far from 3.3 rad/s; DE does not.
    assert abs(local.values["w"] - 3.3) > 0.5
    assert found.cost < 0.01 * local.cost
    assert abs(found.values["w"] - 3.3) < 5 * found.parameters["w"].stderr
    # Seeded: the same seed gives the same result.
    assert again.values == found.values


def test_de_needs_finite_bounds():
    parameters = Parameters((Parameter("a", 1.0), Parameter("w", 3.0, lower=0.5, upper=6.0)))
    with pytest.raises(FitError, match="finite bounds"):
        minimize(sine, parameters, method="de", args=SINE_ARGS)


def test_unknown_method_and_nothing_to_fit_are_errors():
    with pytest.raises(FitError, match="unknown method 'gauss'"):
        minimize(sine, sine_parameters(), method="gauss", args=SINE_ARGS)
    fixed = Parameters((Parameter("a", 1.0, vary=False), Parameter("w", 3.0, vary=False)))
    with pytest.raises(FitError, match="no free parameter"):
        minimize(sine, fixed, args=SINE_ARGS)


def test_sobol_starts_stratify_the_internal_box_and_are_seeded():
    parameters = sine_parameters()
    starts = sobol_starts(parameters, 64, seed=5)
    assert starts.shape == (64, 2)
    assert np.all((starts[:, 0] >= 0.1) & (starts[:, 0] <= 5.0))
    assert np.all((starts[:, 1] >= 0.5) & (starts[:, 1] <= 6.0))
    # A scrambled Sobol design of 2^6 points puts exactly one point in each of 64
    # equal slices of every coordinate: uniform for 'a', log-uniform for 'w'.
    a_bins = np.floor((starts[:, 0] - 0.1) / (5.0 - 0.1) * 64).astype(int)
    w_bins = np.floor(np.log(starts[:, 1] / 0.5) / math.log(6.0 / 0.5) * 64).astype(int)
    assert sorted(a_bins) == list(range(64))
    assert sorted(w_bins) == list(range(64))
    np.testing.assert_array_equal(starts, sobol_starts(parameters, 64, seed=5))
    assert not np.array_equal(starts, sobol_starts(parameters, 64, seed=6))
    # A count that is not a power of two takes the first points of the design.
    np.testing.assert_array_equal(sobol_starts(parameters, 10, seed=5), starts[:10])


def test_sobol_starts_need_finite_bounds():
    parameters = Parameters((Parameter("a", 1.0, lower=0.0, transform="log"),))
    with pytest.raises(FitError, match="finite bounds"):
        sobol_starts(parameters, 8, seed=0)


def test_lmfit_conf_interval_works_on_the_kept_result():
    m = minimize(sine, sine_parameters(w=3.2), method="lmfit", args=SINE_ARGS)
    intervals = lmfit.conf_interval(m.native.minimizer, m.native, sigmas=[2])
    (_, low), (_, best), (_, high) = intervals["w"]
    # The profile interval brackets the optimum. lmfit's profile takes the F test with
    # (1, N - P) degrees of freedom, so for a linear model the 2-sigma half-width is
    # t_{N-P}(Phi(2)) linearised standard errors (2.03 for 80 points); this model is
    # nearly linear near its optimum, so allow 1 % for its curvature.
    assert low < best < high
    assert best == pytest.approx(m.values["w"], rel=1e-6)
    quantile = scipy.stats.t.ppf(scipy.stats.norm.cdf(2.0), m.native.nfree)
    half_width = (high - low) / 2
    assert half_width == pytest.approx(quantile * m.parameters["w"].stderr, rel=0.01)
