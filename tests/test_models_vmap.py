"""vmap over parameter batches and frequency vectors equals a loop; float64 throughout."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

import seatfit  # noqa: F401  (importing seatfit switches JAX to float64)
from seatfit import models

FREQUENCY_HZ = np.linspace(0.5, 20.0, 41)


def test_importing_seatfit_enables_float64():
    assert jax.config.jax_enable_x64
    assert jnp.asarray(1.0).dtype == jnp.float64


@pytest.mark.parametrize("name", ["2dof", "11dof"])
@pytest.mark.parametrize("kind", models.KINDS)
def test_vmap_over_parameters_and_frequencies_equals_loop(name, kind):
    model = models.load(name)
    rng = np.random.default_rng(11)
    theta = model.vector(model.default_parameters())
    batch = theta * np.exp(rng.normal(0.0, 0.3, (2, 3, theta.size)))
    fn = models.response_function(model, kind, jit=True)

    batched = np.asarray(fn(batch, FREQUENCY_HZ))
    looped = np.array([[np.asarray(fn(t, FREQUENCY_HZ)) for t in row] for row in batch])
    trailing = (model.dof,) if kind == "transmissibility" else ()
    assert batched.shape == (2, 3, FREQUENCY_HZ.size, *trailing)
    assert batched.dtype == np.complex128
    # The same arithmetic per element, batched or not: equal up to reassociation (~eps).
    np.testing.assert_allclose(batched, looped, rtol=1e-13, atol=0)

    grids = np.stack([FREQUENCY_HZ, FREQUENCY_HZ[::-1] * 0.5, FREQUENCY_HZ + 3.0])
    over_grids = np.asarray(jax.jit(jax.vmap(lambda f: fn(theta, f)))(grids))
    np.testing.assert_allclose(
        over_grids, np.array([np.asarray(fn(theta, f)) for f in grids]), rtol=1e-13, atol=0
    )
