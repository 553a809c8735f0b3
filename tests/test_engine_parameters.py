"""Parameters: validation, ties, and the map between internal and physical values."""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from seatfit import FitError
from seatfit.fitting import Parameter, Parameters


def example() -> Parameters:
    return Parameters(
        (
            Parameter("m", 5.0, vary=False, unit="kg"),
            Parameter("k", 2.0e4, lower=1.0e3, upper=1.0e6, transform="log", unit="N/m"),
            Parameter("c", 300.0, lower=0.0, transform="log", unit="N s/m"),
            Parameter("k2", 0.0, tie="k", ratio=0.5, unit="N/m"),
            Parameter("offset", -1.5, lower=-10.0, upper=10.0),
        )
    )


def test_names_values_and_ties_are_resolved():
    p = example()
    assert p.names == ("m", "k", "c", "k2", "offset")
    assert p.free_names == ("k", "c", "offset")
    assert p.n_free == 3
    # The tied value is computed on construction, whatever value was given.
    assert p["k2"].value == 0.5 * 2.0e4
    assert p.values == {"m": 5.0, "k": 2.0e4, "c": 300.0, "k2": 1.0e4, "offset": -1.5}
    assert "k" in p and "nope" not in p and len(p) == 5


def test_internal_coordinates_are_logs_for_log_parameters():
    p = example()
    u = p.to_internal()
    np.testing.assert_array_equal(u, [math.log(2.0e4), math.log(300.0), -1.5])
    lo, hi = p.internal_bounds()
    np.testing.assert_array_equal(lo, [math.log(1.0e3), -np.inf, -10.0])
    np.testing.assert_array_equal(hi, [math.log(1.0e6), np.inf, 10.0])
    # A mapping gives values by name; missing free names keep their current value.
    np.testing.assert_allclose(p.to_internal({"c": 1.0}), [math.log(2.0e4), 0.0, -1.5])
    # A batch of physical free values maps row by row.
    batch = p.to_internal(np.array([[1.0e4, 10.0, 0.0], [1.0e5, 20.0, 1.0]]))
    assert batch.shape == (2, 3)
    np.testing.assert_allclose(p.free_physical(batch), [[1.0e4, 10.0, 0.0], [1.0e5, 20.0, 1.0]])


def test_to_physical_resolves_fixed_tied_and_log_values():
    p = example()
    u = np.array([math.log(4.0e4), math.log(50.0), 2.5])
    x = np.asarray(p.to_physical(u))
    np.testing.assert_allclose(x, [5.0, 4.0e4, 50.0, 2.0e4, 2.5], rtol=1e-15)


def test_to_physical_is_jittable_vmappable_and_differentiable():
    p = example()
    u = jnp.asarray(p.to_internal())
    jitted = jax.jit(p.to_physical)(u)
    np.testing.assert_array_equal(np.asarray(jitted), np.asarray(p.to_physical(u)))
    batch = jax.vmap(p.to_physical)(jnp.stack([u, u + 0.1]))
    assert batch.shape == (2, 5)
    jac = np.asarray(jax.jacfwd(p.to_physical)(u))
    # d physical / d u: 0 for the fixed mass, value for log parameters, ratio * value
    # for the tie, 1 for the untransformed offset; it matches transform_jacobian.
    expected = np.zeros((5, 3))
    expected[1, 0], expected[2, 1], expected[3, 0], expected[4, 2] = 2.0e4, 300.0, 1.0e4, 1.0
    np.testing.assert_allclose(jac, expected, rtol=1e-14)
    np.testing.assert_allclose(p.transform_jacobian(np.asarray(u)), expected, rtol=1e-14)


def test_with_values_and_replace_return_validated_copies():
    p = example()
    q = p.with_values({"k": 3.0e4})
    assert q["k"].value == 3.0e4 and q["k2"].value == 1.5e4 and p["k"].value == 2.0e4
    r = p.replace("offset", vary=False)
    assert r.free_names == ("k", "c")
    with pytest.raises(FitError, match="outside its bounds"):
        p.with_values({"k": 10.0})
    with pytest.raises(FitError, match="tied to 'k'"):
        p.with_values({"k2": 1.0})
    with pytest.raises(FitError, match="no parameter named 'zz'"):
        p.replace("zz", value=1.0)


@pytest.mark.parametrize(
    ("items", "message"),
    [
        ([Parameter("a", 1.0, lower=2.0, upper=1.0)], "'a'.*above upper bound"),
        ([Parameter("a", 5.0, lower=0.0, upper=1.0)], "'a'.*outside its bounds"),
        ([Parameter("a", 1.0, lower=1.0, upper=1.0)], "'a'.*set vary=False"),
        ([Parameter("a", math.nan)], "'a'.*not finite"),
        ([Parameter("a", 1.0, lower=math.nan)], "'a'.*NaN"),
        ([Parameter("a", 0.0, transform="log")], "'a'.*needs value > 0"),
        ([Parameter("a", 1.0, lower=-1.0, transform="log")], "'a'.*lower >= 0"),
        ([Parameter("a", 1.0, transform="sqrt")], "'a'.*unknown transform 'sqrt'"),
        ([Parameter("a", 1.0), Parameter("a", 2.0)], "'a' appears twice"),
        ([Parameter("a", 1.0, tie="b")], "'a'.*unknown parameter 'b'"),
        ([Parameter("a", 1.0, tie="a")], "'a'.*unknown parameter 'a'"),
        (
            [Parameter("a", 1.0), Parameter("b", 1.0, tie="a"), Parameter("c", 1.0, tie="b")],
            "'c'.*itself tied",
        ),
        ([Parameter("a", 1.0, tie="b", ratio=math.inf), Parameter("b", 1.0)], "ratio"),
        ([Parameter("", 1.0)], "non-empty string"),
        ([Parameter("a", "1.0")], "value must be a number"),
    ],
)
def test_invalid_parameters_raise_one_clear_line(items, message):
    with pytest.raises(FitError, match=message) as info:
        Parameters(tuple(items))
    assert "\n" not in str(info.value)


def test_wrong_shape_of_free_values_is_an_error():
    with pytest.raises(FitError, match="3 free parameters"):
        example().to_internal(np.zeros((4, 2)))
