"""A single mass on the seat against its closed-form transmissibility (domain.md)."""

import numpy as np
import pytest

from seatfit import models

MASS_KG, STIFFNESS_N_PER_M, DAMPING_N_S_PER_M = 50.0, 5.0e4, 1.0e3


@pytest.fixture(scope="module")
def single_mass():
    return models.parse(
        {
            "name": "one_mass",
            "reference_total_mass_kg": MASS_KG,
            "segments": [{"name": "body", "mass_fraction": 1.0}],
            "links": [
                {
                    "lower": "seat",
                    "upper": "body",
                    "k_n_per_m": STIFFNESS_N_PER_M,
                    "c_n_s_per_m": DAMPING_N_S_PER_M,
                }
            ],
        }
    )


# Through resonance (5.03 Hz for these values) and well above it, where |H| << 1.
FREQUENCY_HZ = np.concatenate([[0.0], np.geomspace(0.01, 200.0, 101), [5.0329212104487]])


def test_single_mass_matches_closed_form(single_mass):
    params = single_mass.default_parameters(MASS_KG)
    assert params == {
        "m_body": MASS_KG,
        "k_seat_body": STIFFNESS_N_PER_M,
        "c_seat_body": DAMPING_N_S_PER_M,
    }
    h = single_mass.response(params, FREQUENCY_HZ, "transmissibility")[:, 0]
    w = 2 * np.pi * FREQUENCY_HZ
    m, k, c = MASS_KG, STIFFNESS_N_PER_M, DAMPING_N_S_PER_M
    modulus = np.sqrt((k**2 + (c * w) ** 2) / ((k - m * w**2) ** 2 + (c * w) ** 2))
    phase = np.arctan2(c * w, k) - np.arctan2(c * w, k - m * w**2)
    # A 1 x 1 solve is one complex division, the closed form a few real operations:
    # both are exact to a few ulps (~1e-15), so 1e-12 leaves three orders of margin.
    np.testing.assert_allclose(np.abs(h), modulus, rtol=1e-12, atol=0)
    np.testing.assert_allclose(np.angle(h), phase, rtol=0, atol=1e-12)
    # The grid crosses the peak: about 1.9 for the damping ratio c / (2 sqrt(k m)) = 0.32.
    assert np.abs(h).max() > 1.8


def test_single_mass_apparent_mass_and_impedance(single_mass):
    params = single_mass.default_parameters(MASS_KG)
    h = single_mass.response(params, FREQUENCY_HZ, "transmissibility")[:, 0]
    am = single_mass.response(params, FREQUENCY_HZ, "apparent_mass")
    z = single_mass.response(params, FREQUENCY_HZ, "impedance")
    w = 2 * np.pi * FREQUENCY_HZ
    np.testing.assert_allclose(am, MASS_KG * h, rtol=1e-14)
    # The same from the seat force (k + j w c)(z0 - z1) over the seat acceleration -w^2 z0.
    # Above 1 rad/s: at low frequency 1 - h cancels to ~w^2 m / k and loses
    # log10(k / (m w^2)) ~ 3 digits at most, so 1e-9 is safe.
    fast = w > 1.0
    force = (STIFFNESS_N_PER_M + 1j * w[fast] * DAMPING_N_S_PER_M) * (1 - h[fast])
    np.testing.assert_allclose(am[fast], force / -(w[fast] ** 2), rtol=1e-9)
    np.testing.assert_allclose(z, 1j * w * MASS_KG * h, rtol=1e-14)
    assert am.dtype == np.complex128 and z.dtype == np.complex128
