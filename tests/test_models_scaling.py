"""Scaling every m, k and c by one factor: the identifiability fact of domain.md."""

import numpy as np
import pytest

from seatfit import models

# 41 points, as in test_models_dense: jit caches by shape, so nothing recompiles.
FREQUENCY_HZ = np.linspace(0.5, 20.0, 41)
# Not powers of two, so that the scaled parameters are rounded, not exact.
FACTORS = (0.37, 3.1)


@pytest.mark.parametrize("name", models.available())
def test_common_scale_leaves_transmissibility_and_scales_apparent_mass(name):
    model = models.load(name)
    theta = model.vector(model.default_parameters())
    theta = theta * np.exp(np.random.default_rng(7).normal(0.0, 0.3, theta.size))
    h = model.response(theta, FREQUENCY_HZ, "transmissibility")
    am = model.response(theta, FREQUENCY_HZ, "apparent_mass")
    z = model.response(theta, FREQUENCY_HZ, "impedance")
    for factor in FACTORS:
        scaled = factor * theta
        # Rounding the scaled parameters perturbs A by ~eps relative; with cond(A) < 1e3
        # (test_models_dense) H moves by < 1e-12 relative.
        np.testing.assert_allclose(
            model.response(scaled, FREQUENCY_HZ, "transmissibility"), h, rtol=1e-11, atol=0
        )
        np.testing.assert_allclose(
            model.response(scaled, FREQUENCY_HZ, "apparent_mass"), factor * am, rtol=1e-11
        )
        np.testing.assert_allclose(
            model.response(scaled, FREQUENCY_HZ, "impedance"), factor * z, rtol=1e-11
        )


@pytest.mark.parametrize("name", models.available())
def test_default_set_scales_with_total_mass(name):
    """default_parameters(total_mass_kg) is the 60 kg set scaled: same curves, mass scaled."""
    model = models.load(name)
    reference = model.default_parameters()
    heavy = model.default_parameters(total_mass_kg=84.0)
    assert sum(heavy[m] for m in model.mass_names) == pytest.approx(84.0, rel=1e-14)
    for parameter, value in heavy.items():
        assert value == pytest.approx(reference[parameter] * 84.0 / 60.0, rel=1e-14)
    np.testing.assert_allclose(
        model.response(heavy, FREQUENCY_HZ, "transmissibility"),
        model.response(reference, FREQUENCY_HZ, "transmissibility"),
        rtol=1e-11,
    )
