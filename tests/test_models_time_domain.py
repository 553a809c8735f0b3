"""A time-domain integration reaches the frequency-domain steady state."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from seatfit import models

FREQUENCIES_HZ = (2.0, 5.0, 10.0)
# Transients must decay to this fraction of their initial size before the fit window.
TRANSIENT_LEFT = 1e-6
FIT_PERIODS = 2


def steady_state_by_integration(model, theta, frequency_hz):
    """Complex amplitude of every segment under z0 = sin(w t), from solve_ivp.

    Starts at rest and integrates ``M z'' + C z' + K z = kb z0 + cb z0'`` until the
    slowest mode has decayed by TRANSIENT_LEFT, then least-squares fits
    ``a sin(w t) + b cos(w t)`` over FIT_PERIODS whole periods: H = a + j b, since the
    steady state is Im(H e^{jwt}) for the seat motion Im(e^{jwt}).
    """
    M, K, C, kb, cb = model.matrices(theta)
    n = model.dof
    inv_m = 1.0 / np.diag(M)
    state = np.block([[np.zeros((n, n)), np.eye(n)], [-inv_m[:, None] * K, -inv_m[:, None] * C]])
    # Every free mode decays at least as fast as exp(-sigma t), sigma the smallest
    # decay rate of the state matrix (10-16 s^-1 for the default sets, so ~1 s).
    sigma = -np.linalg.eigvals(state).real.max()
    w = 2 * np.pi * frequency_hz
    period = 2 * np.pi / w
    settle = np.log(1 / TRANSIENT_LEFT) / sigma
    t_end = (np.ceil(settle / period) + FIT_PERIODS) * period

    def rhs(t, y):
        forcing = inv_m * (kb * np.sin(w * t) + cb * w * np.cos(w * t))
        return state @ y + np.concatenate([np.zeros(n), forcing])

    # DOP853 at rtol 1e-10: the global error stays ~1e-8 over the ~10^4 steps the
    # stiffest, most damped mode (|lambda| up to ~2000 s^-1) forces on an explicit method.
    solution = solve_ivp(
        rhs,
        (0.0, t_end),
        np.zeros(2 * n),
        method="DOP853",
        rtol=1e-10,
        atol=1e-12,
        dense_output=True,
    )
    assert solution.success, solution.message
    t = np.linspace(t_end - FIT_PERIODS * period, t_end, 50 * FIT_PERIODS, endpoint=False)
    basis = np.column_stack([np.sin(w * t), np.cos(w * t)])
    (a, b), *_ = np.linalg.lstsq(basis, solution.sol(t)[:n].T, rcond=None)
    return a + 1j * b


@pytest.mark.parametrize("name", models.available())
def test_time_domain_steady_state_matches_frequency_response(name):
    model = models.load(name)
    theta = model.vector(model.default_parameters())
    h = model.response(theta, np.array(FREQUENCIES_HZ), "transmissibility")
    for row, frequency_hz in enumerate(FREQUENCIES_HZ):
        simulated = steady_state_by_integration(model, theta, frequency_hz)
        amplitude_error = np.abs(simulated) / np.abs(h[row]) - 1
        phase_error_deg = np.degrees(np.angle(simulated / h[row]))
        # What is left of the transient (1e-6 of the response, times an initial size of
        # a few) plus the integration error (~1e-8) is expected below ~1e-5 relative;
        # allow 10x that. These bounds are 50x (amplitude) and 1000x (phase) tighter
        # than the acceptance of 0.5 % and 1 degree.
        assert np.max(np.abs(amplitude_error)) < 1e-4, (frequency_hz, amplitude_error)
        assert np.max(np.abs(phase_error_deg)) < 1e-3, (frequency_hz, phase_error_deg)
