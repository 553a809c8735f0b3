"""Frequency responses of a model as pure JAX functions of its parameter vector.

All functions take ``theta`` of shape (P,) in ``model.parameter_names`` order (SI
units: kg, N/m, N s/m) and ``frequency_hz`` of shape (F,), and are jit-able,
differentiable in forward and reverse mode and vmap-able over either argument.

The transmissibility is computed link by link: the entries of ``A`` and ``b`` are
assembled from the per-link dynamic stiffness ``z_l = k_l + j w c_l`` and solved by the
sparse ``L D L^T`` elimination of ``_solve.py``, every entry an array over frequencies.
Its JVP is exact and cheap because each link enters ``A`` as a rank-one term:
with ``e_l`` the link's incidence row, ``s_l`` 1 for a link to the seat,
``q_l = s_l - e_l . H`` and ``g_i = A^-1 e_i`` (a column of the symmetric ``A^-1``),

    dH_i = sum_l (e_l . g_i) q_l dz_l + sum_j g_ij H_j d(w^2 m_j),
    dz_l = dk_l + j (w dc_l + c_l dw).

So a tangent costs one multiply-add per link and mass once ``g_i`` is known, and
``g_i`` (one more sparse solve) is computed only for the segments a caller uses: XLA
drops the others when only some columns of ``H`` are differentiated (a seat-to-head fit
needs ``g_head`` alone). That is the cheaper rule for a few columns (``"by_column"``).
For many (curves of every segment, the apparent mass) one solve per tangent is cheaper
to run and far smaller to compile (``"by_tangent"``): ``dH = A^-1 (db - dA H)``, whose
right-hand side is ``sum_l q_l dz_l e_l + sum_j H_j d(w^2 m_j) e_j``. Both give every
column's exact tangent; :func:`transmissibility` picks by the columns its caller names.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import jax
import jax.numpy as jnp
import numpy as np
from jax.custom_derivatives import SymbolicZero

from seatfit._errors import ModelError
from seatfit.models._curves import part_curve
from seatfit.models._model import KINDS, Model
from seatfit.models._solve import (
    SparseElimination,
    SparseFactors,
    entry_key,
    sparse_factor,
    sparse_solve,
)

#: Most columns a caller may use for the tangent rule ``"by_column"`` (one sparse solve
#: per column); more take ``"by_tangent"`` (one per tangent). 11dof, 8 starts, a
#: Jacobian of the seat-to-head curve: ``by_column`` runs faster; of the curves of all
#: 11 segments and the apparent mass: ``by_tangent`` compiles in half the time and runs
#: faster too (measurements in the commit that set this).
BY_COLUMN_MOST = 2


def transmissibility(model: Model, theta, frequency_hz, columns=None) -> jax.Array:
    """Complex transmissibility seat -> every segment, shape (F, n) (dimensionless).

    ``columns``: the segment indices the caller uses (None: any), which only choose the
    cheaper tangent rule (module docstring); every column and its derivative is exact
    either way.
    """
    s = model.structure
    theta = jnp.asarray(theta)
    w = 2.0 * jnp.pi * jnp.asarray(frequency_hz)
    m, k, c = theta[s.mass_index], theta[s.stiffness_index], theta[s.damping_index]
    few = columns is not None and len(set(columns)) <= BY_COLUMN_MOST
    return _link_solver(model, "by_column" if few else "by_tangent")(m, k, c, w)


class _LinkSolver:
    """``H (F, n)`` from masses (n,) kg, stiffness (L,) N/m, damping (L,) N s/m and
    ``w`` (F,) rad/s, with the link-wise JVP of the module docstring."""

    def __init__(self, model: Model, rule: str):
        s = model.structure
        self.size = model.dof
        # (upper, lower) node of every link; lower is None for a link to the seat.
        self.links = tuple(
            (int(np.flatnonzero(row > 0)[0]), None if seat else int(np.flatnonzero(row < 0)[0]))
            for row, seat in zip(s.incidence, s.seat_link, strict=True)
        )
        self.plan = SparseElimination.of(
            self.size, [(u, v) for u, v in self.links if v is not None]
        )
        self.function = jax.custom_jvp(self.responses)
        tangents = {"by_column": self._by_column, "by_tangent": self._by_tangent}[rule]
        self.function.defjvp(lambda p, t: self.jvp(p, t, tangents), symbolic_zeros=True)

    def __call__(self, m, k, c, w):
        return self.function(m, k, c, w)

    def factorise(self, m, k, c, w):
        """Factors of ``A`` and the transmissibility {segment: (F,)} at these values."""
        z = [k[link] + 1j * (w * c[link]) for link in range(len(self.links))]
        entries = {(i, i): -(w * w) * m[i] for i in range(self.size)}
        seat = {}
        for link, (u, v) in enumerate(self.links):
            entries[(u, u)] = entries[(u, u)] + z[link]
            if v is None:
                seat[u] = seat[u] + z[link] if u in seat else z[link]
            else:
                entries[(v, v)] = entries[(v, v)] + z[link]
                key = entry_key(u, v)
                entries[key] = entries[key] - z[link] if key in entries else -z[link]
        factors = sparse_factor(self.plan, entries)
        return factors, sparse_solve(self.plan, factors, seat)

    def responses(self, m, k, c, w):
        _, h = self.factorise(m, k, c, w)
        return self._columns(h)

    def _columns(self, values: dict[int, jax.Array]) -> jax.Array:
        # Every segment of a loaded model is linked (to the seat, through the chain), so
        # every row of a solve is present.
        return jnp.stack([values[i] for i in range(self.size)], axis=-1)

    def jvp(self, primals, tangents, rule):
        m, k, c, w = primals
        dm, dk, dc, dw = (None if type(t) is SymbolicZero else t for t in tangents)
        factors, h = self.factorise(m, k, c, w)
        q = [(1.0 if v is None else h[v]) - h[u] for u, v in self.links]
        # Tangents of z_l = k_l + j w c_l and of w^2 m_j; None where every input they
        # depend on has a symbolic-zero tangent (e.g. frequencies, or fixed masses).
        dz = [
            _add(
                None if dk is None else dk[link],
                None if dc is None else 1j * (w * dc[link]),
                None if dw is None else 1j * (dw * c[link]),
            )
            for link in range(len(self.links))
        ]
        dmass = [
            _add(
                None if dm is None else (w * w) * dm[j],
                None if dw is None else 2.0 * w * dw * m[j],
            )
            for j in range(self.size)
        ]
        return self._columns(h), self._columns(rule(factors, h, q, dz, dmass))

    def _by_column(self, factors, h, q, dz, dmass) -> dict[int, jax.Array]:
        """``dH_i`` from ``g_i = A^-1 e_i``: one solve per column (module docstring)."""
        dh = {}
        for i in range(self.size):
            g = sparse_solve(self.plan, factors, {i: jnp.ones_like(factors.pivots[i])})
            by_link = [
                (g[u] - (0.0 if v is None else g[v])) * ql
                for (u, v), ql in zip(self.links, q, strict=True)
            ]
            by_mass = [g[j] * h[j] for j in range(self.size)]
            # Materialise the coefficients: otherwise XLA fuses the whole elimination
            # into the tangent loop and repeats it for every tangent (for every
            # parameter of a Jacobian).
            by_link, by_mass = jax.lax.optimization_barrier((by_link, by_mass))
            terms = [
                a * t for a, t in zip(by_link + by_mass, dz + dmass, strict=True) if t is not None
            ]
            dh[i] = sum(terms[1:], terms[0]) if terms else jnp.zeros_like(h[i])
        return dh

    def _by_tangent(self, factors, h, q, dz, dmass) -> dict[int, jax.Array]:
        """``dH = A^-1 (db - dA H)``: one solve per tangent (module docstring)."""
        # Materialised, as in ``_by_column``: the factors are the tangents' coefficients.
        pivots, multipliers, h, q = jax.lax.optimization_barrier(
            (dict(factors.pivots), dict(factors.multipliers), h, q)
        )
        rhs = {}
        for (u, v), ql, t in zip(self.links, q, dz, strict=True):
            if t is not None:
                _accumulate(rhs, u, ql * t)
                if v is not None:
                    _accumulate(rhs, v, -(ql * t))
        for j, t in enumerate(dmass):
            if t is not None:
                _accumulate(rhs, j, h[j] * t)
        x = sparse_solve(self.plan, SparseFactors(pivots, multipliers), rhs)
        return {i: x[i] if i in x else jnp.zeros_like(h[i]) for i in range(self.size)}


def _accumulate(rows: dict, i: int, value) -> None:
    rows[i] = rows[i] + value if i in rows else value


def _add(*terms):
    """Sum of the terms that are not None; None when all are."""
    present = [t for t in terms if t is not None]
    return sum(present[1:], present[0]) if present else None


@cache
def _link_solver(model: Model, rule: str) -> _LinkSolver:
    return _LinkSolver(model, rule)


def part_transmissibility(model: Model, h: jax.Array, theta, part: str) -> jax.Array:
    """Transmissibility (F,) of body part ``part`` from the segments' ``h`` (F, n): see
    :func:`seatfit.models._curves.part_curve`."""
    return part_curve(model, h, theta, part, jnp)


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
