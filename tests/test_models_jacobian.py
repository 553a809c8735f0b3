"""Forward- and reverse-mode Jacobians against central finite differences."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from seatfit import models

FREQUENCY_HZ = jnp.linspace(0.5, 20.0, 8)
STEP = 1e-5  # in log-parameters


def log_parameter_outputs(model):
    """phi = log(theta) -> [|H_head|, Re H, Im H (every segment), Re AM, Im AM / total]."""
    transmissibility = models.response_function(model, "transmissibility")
    apparent_mass = models.response_function(model, "apparent_mass")
    head = model.segment_index("head")

    def outputs(phi):
        theta = jnp.exp(phi)
        h = transmissibility(theta, FREQUENCY_HZ)
        am = apparent_mass(theta, FREQUENCY_HZ) / jnp.sum(theta[: model.dof])
        return jnp.concatenate(
            [jnp.abs(h[:, head]), h.real.ravel(), h.imag.ravel(), am.real, am.imag]
        )

    return outputs


@pytest.mark.parametrize("name", models.available())
def test_jacobians_agree_with_central_differences(name):
    model = models.load(name)
    phi = jnp.log(model.vector(model.default_parameters()))
    outputs = log_parameter_outputs(model)
    forward = np.asarray(jax.jit(jax.jacfwd(outputs))(phi))
    reverse = np.asarray(jax.jit(jax.jacrev(outputs))(phi))
    assert forward.dtype == reverse.dtype == np.float64
    outputs_per_frequency = 1 + 2 * model.dof + 2
    assert forward.shape == (outputs_per_frequency * FREQUENCY_HZ.size, phi.size)
    # Both modes apply the same exact linear rule; they differ by rounding only.
    np.testing.assert_allclose(forward, reverse, rtol=0, atol=1e-12)

    # All 2P shifted parameter vectors in one vmapped call.
    shifts = STEP * np.eye(phi.size)
    batch = jax.jit(jax.vmap(outputs))
    central = np.asarray((batch(phi + shifts) - batch(phi - shifts)) / (2 * STEP)).T
    # Error of the central difference: truncation h^2 |g'''| / 6 plus rounding
    # ~eps |g| / h. The outputs are O(1) (|H| < 3, AM / total < 3); their third
    # log-derivatives are a few (measured with h = 1e-3: error ~2e-6, i.e. |g'''| / 6 ~ 2),
    # so truncation ~2e-10 and rounding ~2.2e-16 * 3 / 1e-5 ~ 7e-11. 1e-8 is 30x that;
    # a wrong derivative of any parameter would be off by ~1e-3 or more.
    np.testing.assert_allclose(forward, central, rtol=0, atol=1e-8)
    assert np.abs(forward).max() > 0.1  # the outputs do depend on the parameters


@pytest.mark.parametrize("name", models.available())
def test_both_tangent_rules_give_every_columns_derivative(name):
    # The columns a caller names only choose the rule (one solve per column, or one per
    # tangent); each gives the exact derivative of every column, to rounding.
    from seatfit.models._response import transmissibility

    model = models.load(name)
    phi = jnp.log(model.vector(model.default_parameters()))
    head = (model.segment_index("head"),)

    def stacked(columns):
        def h(phi):
            z = transmissibility(model, jnp.exp(phi), FREQUENCY_HZ, columns)
            return jnp.concatenate([z.real.ravel(), z.imag.ravel()])

        return np.asarray(jax.jit(jax.jacfwd(h))(phi))

    by_column, by_tangent = stacked(head), stacked(None)
    # |dH/d log p| is O(1) here (the forward-mode test above); two exact rules differ by
    # rounding, ~1e-15 per term over at most a few dozen terms.
    np.testing.assert_allclose(by_column, by_tangent, rtol=0, atol=1e-12)
    assert np.abs(by_tangent).max() > 0.1
