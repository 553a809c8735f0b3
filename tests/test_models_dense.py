"""Every shipped model: JAX responses against a dense complex numpy solve, f -> 0 limits."""

import numpy as np
import pytest

from seatfit import models

NAMES = models.available()
# 0 Hz (the static limit), two frequencies near it, then up to well above the 20 Hz of
# the data, log-spaced. One grid for every test here: each model compiles once per kind.
NEAR_ZERO_HZ = np.array([1e-3, 1e-2])
FREQUENCY_HZ = np.concatenate([[0.0], NEAR_ZERO_HZ, np.geomspace(0.05, 50.0, 38)])


def parameter_sets(model):
    """The default set, every preset and a seeded random log-normal perturbation."""
    theta = model.vector(model.default_parameters())
    sets = {"default": theta}
    sets.update({name: model.vector(model.parameters(name)) for name in model.presets})
    rng = np.random.default_rng(20240601)
    sets["perturbed"] = theta * np.exp(rng.normal(0.0, 0.5, theta.size))
    return sets


def dense_responses(model, theta, frequency_hz):
    """Transmissibility (F, n) and the largest condition number of A, one solve per f."""
    M, K, C, kb, cb = model.matrices(theta)
    h, condition = [], 0.0
    for f in frequency_hz:
        w = 2 * np.pi * f
        a = K - w**2 * M + 1j * w * C
        h.append(np.linalg.solve(a, kb + 1j * w * cb))
        condition = max(condition, np.linalg.cond(a))
    return np.array(h), condition


@pytest.mark.parametrize("name", NAMES)
def test_responses_match_dense_solve(name):
    model = models.load(name)
    w = 2 * np.pi * FREQUENCY_HZ
    for label, theta in parameter_sets(model).items():
        reference, condition = dense_responses(model, theta, FREQUENCY_HZ)
        masses = np.diag(model.matrices(theta)[0])
        # Both solves are backward stable, so their difference is about cond(A) * n * eps
        # relative to |H|: below 1e4 * 11 * 2.2e-16 ~ 2.5e-11 for cond(A) < 1e4 (the
        # shipped models and these sets have cond(A) < 1e3). Components down to 1e-3 of
        # the largest could lose that factor in theory; measured, they agree to ~1e-14.
        assert condition < 1e4, f"{name}/{label}: cond(A) = {condition:.3g}"
        h = model.response(theta, FREQUENCY_HZ, "transmissibility")
        am = model.response(theta, FREQUENCY_HZ, "apparent_mass")
        z = model.response(theta, FREQUENCY_HZ, "impedance")
        assert h.shape == (FREQUENCY_HZ.size, model.dof)
        assert h.dtype == am.dtype == z.dtype == np.complex128
        np.testing.assert_allclose(h, reference, rtol=1e-10, atol=0, err_msg=f"{name}/{label}")
        np.testing.assert_allclose(am, reference @ masses, rtol=1e-10, atol=0)
        np.testing.assert_allclose(z, 1j * w * (reference @ masses), rtol=1e-10, atol=0)


@pytest.mark.parametrize("name", NAMES)
def test_apparent_mass_is_seat_force_over_seat_acceleration(name):
    """sum m_i H_i equals the force in the seat links over the seat acceleration."""
    model = models.load(name)
    theta = model.vector(model.default_parameters())
    above_1_hz = FREQUENCY_HZ >= 1.0  # the same grid as above: no new compilation
    w = 2 * np.pi * FREQUENCY_HZ[above_1_hz]
    h = model.response(theta, FREQUENCY_HZ, "transmissibility")[above_1_hz]
    values = dict(zip(model.parameter_names, theta, strict=True))
    force = np.zeros(w.size, dtype=complex)
    for link in model.links:
        if link.lower == models.SEAT:
            i = model.segment_index(link.upper)
            spring_damper = values[link.stiffness_name] + 1j * w * values[link.damping_name]
            force += spring_damper * (1.0 - h[:, i])
    # 1 - H_i cancels at low frequency to ~ w^2 m / k: at 1 Hz and k / m < 1e4 s^-2 that
    # costs at most log10(1e4 / 39) ~ 2.5 digits of the ~1e-14 accuracy of H.
    am = model.response(theta, FREQUENCY_HZ, "apparent_mass")[above_1_hz]
    np.testing.assert_allclose(am, force / -(w**2), rtol=1e-10)


@pytest.mark.parametrize("name", NAMES)
def test_low_frequency_limits(name):
    """H -> 1 and apparent mass -> total mass as f -> 0, at the rate w^2 K^-1 M 1."""
    model = models.load(name)
    for label, theta in parameter_sets(model).items():
        M, K, _, _, _ = model.matrices(theta)
        total = M.trace()
        h = model.response(theta, FREQUENCY_HZ, "transmissibility")[:3]
        am = model.response(theta, FREQUENCY_HZ, "apparent_mass")[:3]
        # Static limit: K 1 = kb (each row of K sums to its seat stiffness), so H = 1.
        np.testing.assert_allclose(h[0], 1.0, rtol=0, atol=1e-12, err_msg=f"{name}/{label}")
        np.testing.assert_allclose(am[0], total, rtol=1e-12)
        # Near 0: H = 1 + w^2 K^-1 M 1 + O(w^3), the static sag under a 1 g-like load;
        # the next term is relatively ~ w |K^-1 C| < 1e-2 at these frequencies.
        sag = np.linalg.solve(K, M @ np.ones(model.dof))
        w2 = (2 * np.pi * NEAR_ZERO_HZ[:, None]) ** 2
        np.testing.assert_allclose(h[1:] - 1.0, w2 * sag, rtol=1e-2, atol=0)
        np.testing.assert_allclose(am[1:] - total, w2[:, 0] * (np.diag(M) @ sag), rtol=1e-2)
