"""The LM step's linear algebra: QR of ``[J D^-1 | r]`` and the SVD of ``R``.

The steps are compared with direct dense solutions in numpy. The comparisons use
quantities that do not depend on the sign or rotation of singular vectors (steps and
singular values), with tolerances from the conditioning of each reference solve.
"""

import jax.numpy as jnp
import numpy as np
import pytest

from seatfit.fitting._lm_linear import _damped_step, _gauss_newton_step, _spectrum

EPS = np.finfo(np.float64).eps


def matrix(rows: int, cols: int, condition: float, seed: int) -> np.ndarray:
    """(rows, cols) with singular values spread log-uniformly from 1 down to 1/condition."""
    rng = np.random.default_rng(seed)
    u, _ = np.linalg.qr(rng.standard_normal((rows, min(rows, cols))))
    v, _ = np.linalg.qr(rng.standard_normal((cols, min(rows, cols))))
    s = np.logspace(0.0, -np.log10(condition), min(rows, cols))
    return u @ np.diag(s) @ v.T


@pytest.mark.parametrize("rows, cols", [(200, 8), (40, 24), (9, 8)])
def test_singular_values_match_numpy(rows, cols):
    a = matrix(rows, cols, 1e10, seed=rows)
    r = np.random.default_rng(1).standard_normal(rows)
    spectrum, _ = _spectrum(jnp.asarray(a), jnp.asarray(r))
    expected = np.sort(np.linalg.svd(a, compute_uv=False))
    got = np.sort(np.sqrt(np.asarray(spectrum.s2)))
    # Backward-stable QR and SVD: absolute error a small multiple of eps * s_max (= 1).
    np.testing.assert_allclose(got, expected, rtol=0, atol=100 * EPS)


@pytest.mark.parametrize("rows, cols", [(200, 8), (40, 24)])
def test_damped_step_solves_the_regularised_normal_equations(rows, cols):
    a = matrix(rows, cols, 1e10, seed=cols)
    r = np.random.default_rng(2).standard_normal(rows)
    scale = np.linspace(0.5, 3.0, cols)
    damping = 1e-3  # relative to s_max^2 = 1: the reference system has condition ~1e3
    spectrum, p = _spectrum(jnp.asarray(a / scale), jnp.asarray(r))
    v = np.asarray(_damped_step(spectrum, p, jnp.asarray(scale), damping))
    # min ||a v + r||^2 + lam ||D v||^2  <=>  (a^T a + lam D^2) v = -a^T r
    expected = np.linalg.solve(a.T @ a + damping * np.diag(scale**2), -a.T @ r)
    np.testing.assert_allclose(v, expected, rtol=1e-10, atol=1e-12 * np.abs(expected).max())


def test_gauss_newton_step_is_the_least_squares_solution():
    # Condition 1e4: the solution is determined to ~cond * eps ~ 2e-12 relative.
    a = matrix(200, 8, 1e4, seed=3)
    r = np.random.default_rng(3).standard_normal(200)
    scale = np.linspace(1.0, 10.0, 8)
    spectrum, p = _spectrum(jnp.asarray(a / scale), jnp.asarray(r))
    x = np.asarray(_gauss_newton_step(spectrum, p, jnp.asarray(scale)))
    expected = np.linalg.lstsq(a, -r, rcond=None)[0]
    np.testing.assert_allclose(x, expected, rtol=1e-9)


def test_fewer_residuals_than_unknowns_gives_the_minimum_norm_step():
    # 3 residuals, 5 unknowns: R is padded to square, two singular values are exactly
    # zero and are dropped, and the step is the minimum-norm solution of a x = -r.
    a = np.random.default_rng(4).standard_normal((3, 5))
    r = np.random.default_rng(5).standard_normal(3)
    spectrum, p = _spectrum(jnp.asarray(a), jnp.asarray(r))
    assert int(np.sum(np.asarray(spectrum.s2) > np.asarray(spectrum.cut))) == 3
    x = np.asarray(_gauss_newton_step(spectrum, p, jnp.ones(5)))
    expected = np.linalg.lstsq(a, -r, rcond=None)[0]
    np.testing.assert_allclose(x, expected, rtol=1e-12, atol=1e-13)
