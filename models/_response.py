"""Frequency responses of a model as pure JAX functions of its parameter vector.

All functions take ``theta`` of shape (P,) in ``model.parameter_names`` order (SI
units: kg, N/m, N s/m) and ``frequency_hz`` of shape (F,), and are jit-able,
differentiable in forward and reverse mode and vmap-able over either argument.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import jax
import jax.numpy as jnp

from seatfit._errors import ModelError
from seatfit.models._model import Model
from seatfit.models._solve import solve

KINDS = ("transmissibility", "apparent_mass", "impedance")


def dynamic_system(model: Model, theta: jax.Array, frequency_hz: jax.Array):
    """Dynamic stiffness ``A`` (F, n, n) and seat input ``b`` (F, n), complex.

    ``A = K - w^2 M + j w C`` and ``b = kb + j w cb`` with ``w = 2 pi f`` in rad/s.
    """
    s = model.structure
    theta = jnp.asarray(theta)
    m = theta[s.mass_index]
    k = theta[s.stiffness_index]
    c = theta[s.damping_index]
    E = jnp.asarray(s.incidence)
    seat = jnp.asarray(s.seat_link)
    w = 2.0 * jnp.pi * jnp.asarray(frequency_hz)[:, None]
    # Per-link dynamic stiffness k + j w c, then assembly E^T diag(z) E per frequency.
    z = k[None, :] + 1j * w * c[None, :]
    a = jnp.einsum("li,fl,lj->fij", E, z, E) - (w**2)[:, :, None] * jnp.diag(m)[None]
    b = jnp.einsum("li,fl->fi", E, z * seat[None, :])
    return a, b


def transmissibility(model: Model, theta, frequency_hz) -> jax.Array:
    """Complex transmissibility seat -> every segment, shape (F, n) (dimensionless)."""
    a, b = dynamic_system(model, theta, frequency_hz)
    return solve(a, b)


def apparent_mass(model: Model, theta, frequency_hz) -> jax.Array:
    """Complex apparent mass ``sum_i m_i H_i`` in kg, shape (F,)."""
    h = transmissibility(model, theta, frequency_hz)
    m = jnp.asarray(theta)[model.structure.mass_index]
    return h @ m.astype(h.dtype)


def impedance(model: Model, theta, frequency_hz) -> jax.Array:
    """Complex driving-point mechanical impedance ``j w AM`` in N s/m, shape (F,)."""
    w = 2.0 * jnp.pi * jnp.asarray(frequency_hz)
    return 1j * w * apparent_mass(model, theta, frequency_hz)


_FUNCTIONS = {
    "transmissibility": transmissibility,
    "apparent_mass": apparent_mass,
    "impedance": impedance,
}


def check_kind(kind: str) -> str:
    if kind not in _FUNCTIONS:
        raise ModelError(f"unknown response kind '{kind}'", fix=f"use one of: {', '.join(KINDS)}")
    return kind


@cache
def response_function(model: Model, kind: str, jit: bool = False) -> Callable:
    """``fn(theta, frequency_hz)`` for one response kind of ``model``.

    Batched ``theta`` (..., P) is handled by ``vmap``; with ``jit=True`` the function
    is compiled once per model, kind and input shape and cached.
    """
    base = _FUNCTIONS[check_kind(kind)]

    def fn(theta, frequency_hz):
        theta = jnp.asarray(theta)
        g = lambda t: base(model, t, frequency_hz)  # noqa: E731
        for _ in range(theta.ndim - 1):
            g = jax.vmap(g)
        return g(theta)

    return jax.jit(fn) if jit else fn
