"""A model's curves by response key: the one place a key becomes a model curve.

:func:`response_curves` turns a model, its parameter vector, frequencies (Hz) and
response keys (``stht``, ``tr_<part>``, ``apparent_mass``, ``impedance``; see
``_keys.py``) into complex curves (F,) each; the modulus and the phase are their
``abs`` and ``angle``. Two paths compute the same numbers (to rounding):

- ``backend="jax"``: the JAX responses of ``_response.py`` (the sparse elimination with
  its exact derivative), traceable under ``jit``, ``grad`` and ``vmap``: the residual of
  a fit. :func:`curves_of` gives the same curves as numpy arrays from the compiled
  response of each kind (:meth:`Model.response`): synthesis and simulation.
- ``backend="numpy"``: a dense numpy solve of ``(K - w^2 M + j w C) z = kb + j w cb`` at
  every frequency (one batched LAPACK call), which loads no JAX: figures drawn from
  saved results (``seatfit.reports``) and the numpy baselines of ``seatfit.benchmarks``.

From the segments' transmissibility ``H`` (F, n) both derive the rest alike: a body
part's curve is its centre-of-mass motion (:meth:`Model.part_weights`), the apparent
mass ``sum_i m_i H_i`` (kg) and the impedance ``j w`` times it (N s/m).
"""

from __future__ import annotations

from collections.abc import Sequence
from functools import cache

import numpy as np

from seatfit.models._keys import kind_of
from seatfit.models._model import Model

BACKENDS = ("jax", "numpy")


def response_curves(
    model: Model, theta, frequency_hz, keys: Sequence[str], *, backend: str = "jax"
) -> dict:
    """Complex curve (F,) of each response key, in the order of ``keys``.

    ``theta`` (P,) in ``model.parameter_names`` order, SI units (with
    ``backend="numpy"`` also a mapping of parameter values); ``frequency_hz`` (F,).
    JAX arrays with ``backend="jax"``, numpy arrays with ``backend="numpy"``;
    :func:`curves_of` gives numpy arrays from the compiled JAX responses.
    """
    kinds = {key: kind_of(key) for key in keys}
    if backend == "jax":
        import jax.numpy as xp

        from seatfit.models._response import transmissibility

        h = transmissibility(model, theta, frequency_hz, _columns_read(model, kinds.values()))
    elif backend == "numpy":
        xp = np
        theta = model.vector(theta)
        frequency_hz = np.asarray(frequency_hz, dtype=np.float64)
        h = dense_transmissibility(model, theta, frequency_hz)
    else:
        raise ValueError(f"unknown backend {backend!r}; use one of {BACKENDS}")
    # The whole body's curves before the parts': a fit's compiled residual stays the
    # one it was before this function (the same numbers to the last bit).
    whole = {}
    if any(kind != "transmissibility" for kind, _ in kinds.values()):
        am = h @ xp.asarray(theta)[model.structure.mass_index].astype(h.dtype)
        w = 2.0 * xp.pi * xp.asarray(frequency_hz)
        whole = {"apparent_mass": am, "impedance": 1j * w * am}
    return {
        key: part_curve(model, h, theta, part, xp) if kind == "transmissibility" else whole[kind]
        for key, (kind, part) in kinds.items()
    }


def _columns_read(model: Model, kinds) -> tuple[int, ...] | None:
    """The segment columns of ``H`` that curves of these (kind, part) pairs read; None
    where a whole-body curve reads them all."""
    if any(kind != "transmissibility" for kind, _ in kinds):
        return None
    return tuple(
        sorted({int(i) for _, part in kinds for i in np.flatnonzero(model.part_weights(part))})
    )


def part_curve(model: Model, h, theta, part: str, xp=np):
    """Transmissibility (F,) of body part ``part`` from the segments' ``h`` (F, n).

    A part within one segment (or the segment itself) moves with it: that column of
    ``h``. A part spread over several segments moves as its centre of mass,
    ``sum_j a_j m_j H_j / sum_j a_j m_j`` with the shares ``a_j`` of
    :meth:`Model.part_weights` and the masses ``m_j`` (kg) of ``theta``. ``xp`` is the
    array namespace of ``h`` (numpy or ``jax.numpy``).
    """
    shares = np.asarray(model.part_weights(part))
    (holders,) = np.nonzero(shares)
    if holders.size == 1:
        return h[:, holders[0]]
    w = xp.asarray(shares) * xp.asarray(theta)[model.structure.mass_index]
    return h @ (w / xp.sum(w)).astype(h.dtype)


def dense_transmissibility(model: Model, theta, frequency_hz) -> np.ndarray:
    """Complex transmissibility (F, n) of every segment by a dense numpy solve.

    ``A = K - w^2 M + j w C`` (F, n, n) is assembled with one matrix product from the
    per-link dynamic stiffness ``z = k + j w c`` and solved with one batched LAPACK
    call; columns in ``model.segments`` order, as ``model.response(..., "transmissibility")``.
    ``theta``: a (P,) vector or a mapping of every parameter's value (SI units).
    """
    theta = model.vector(theta)
    assembly, seat_input = _assembly(model)
    s = model.structure
    n = model.dof
    w = 2.0 * np.pi * np.asarray(frequency_hz, dtype=np.float64)  # rad/s
    z = theta[s.stiffness_index] + 1j * w[:, None] * theta[s.damping_index]  # (F, L)
    a = (z @ assembly).reshape(-1, n, n)
    diagonal = np.arange(n)
    a[:, diagonal, diagonal] -= (w**2)[:, None] * theta[s.mass_index]
    b = z @ seat_input
    return np.linalg.solve(a, b[..., None])[..., 0]


@cache
def _assembly(model: Model) -> tuple[np.ndarray, np.ndarray]:
    """``(L, n*n)``: row l is ``vec(e_l e_l^T)``, so ``z @ assembly`` is
    ``vec(E^T diag(z) E)`` per frequency; and the seat input rows ``(L, n)``."""
    s = model.structure
    n = model.dof
    assembly = np.einsum("li,lj->lij", s.incidence, s.incidence).reshape(-1, n * n)
    return assembly, s.incidence * s.seat_link[:, None]


def curves_of(model: Model, theta, frequency_hz, keys: Sequence[str]) -> dict[str, np.ndarray]:
    """The same curves as numpy arrays, from the compiled JAX response of each kind
    (:meth:`Model.response`, which checks ``theta`` and the frequencies): the exact
    curves of a parameter set (synthesis, simulation)."""
    kinds = {key: kind_of(key) for key in keys}
    theta = model.vector(theta)
    whole = {kind: model.response(theta, frequency_hz, kind) for kind, _ in kinds.values()}
    return {
        key: part_curve(model, whole[kind], theta, part)
        if kind == "transmissibility"
        else whole[kind]
        for key, (kind, part) in kinds.items()
    }
