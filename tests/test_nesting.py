"""Containment of model orders through the body regions, and the embedding of a lower
model's parameters into a higher one (``fitting/_nesting.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from seatfit import datasets, models
from seatfit.fitting import build_problem
from seatfit.fitting._nesting import containment, embed, is_exact

PAIRS = {
    ("2dof", "4dof"): True,
    ("2dof", "7dof"): True,
    ("2dof", "11dof"): True,
    ("4dof", "7dof"): False,
    ("4dof", "11dof"): False,
    ("7dof", "11dof"): False,
}


@pytest.mark.parametrize("pair, contained", PAIRS.items())
def test_which_bundled_orders_contain_which(pair, contained):
    lower, higher = (models.load(n) for n in pair)
    assert (containment(lower, higher) is not None) is contained
    assert containment(higher, lower) is None


@pytest.mark.parametrize("higher_name", ["4dof", "7dof", "11dof"])
def test_the_embedded_two_mass_model_has_the_same_curves_with_rigid_inner_links(higher_name):
    lower, higher = models.load("2dof"), models.load(higher_name)
    data = datasets.load("demo")
    problem = build_problem(higher, data, responses=("stht",))
    params = problem.parameters
    # Inner links far stiffer than the box allows: natural frequencies of ~1e4 Hz
    # and above, so the compliance error at 20 Hz is of order (20 / 1e4)^2 = 4e-6.
    for link in higher.links:
        params = params.replace(link.stiffness_name, upper=1e12)
    # A set other than the default one, so that the test does not rest on it.
    values = {**lower.default_parameters(), "k_seat_main_body": 7.1e4, "c_main_body_head": 310.0}
    embedded = embed(lower, higher, values, params)
    f = np.linspace(0.5, 20.0, 60)
    head_low = np.abs(lower.response(values, f)[:, lower.segment_index("head")])
    head_high = np.abs(higher.response(embedded, f)[:, higher.segment_index("head")])
    np.testing.assert_allclose(head_high, head_low, rtol=1e-4)
    # Mass is conserved by the split, segment group by segment group.
    total = sum(embedded[f"m_{s}"] for s in higher.segments)
    assert total == pytest.approx(sum(values[f"m_{s}"] for s in lower.segments), rel=1e-12)
    exact = is_exact(lower, higher, problem.parameters, lower.default_parameters())
    assert exact is (higher_name == "11dof")
