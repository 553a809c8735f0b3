"""Linear solves for the dynamic stiffness of a model, written for XLA on a CPU.

The dynamic stiffness ``A = K - w^2 M + j w C`` of a seated-human model is complex
symmetric with a positive semi-definite imaginary part (every link has a damper) and a
positive definite real part at low frequency. Such matrices factorise stably without
pivoting, in any symmetric elimination order.

:class:`SparseElimination` with :func:`sparse_factor` and :func:`sparse_solve`: an
``L D L^T`` elimination planned once per sparsity pattern (minimum-degree order,
fill-in included) and unrolled over the structurally non-zero entries only. Each entry
is an array over frequencies (and any batch axes), so every operation is elementwise:
XLA fuses the whole factorisation into a few vectorised loops, with no per-frequency
LAPACK call, and the graph grows with the number of links, not with ``n^3``. Chains and
trees factorise without fill-in; the shipped 7 and 11 DOF models have one loop each and
a few fill-in entries.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import jax


@dataclass(frozen=True)
class SparseElimination:
    """Symbolic ``L D L^T`` elimination of a symmetric ``size`` x ``size`` pattern.

    ``steps[t] = (k, later)``: the t-th pivot ``k`` and its neighbours not yet
    eliminated (sorted), i.e. the rows of column ``k`` of ``L`` that are non-zero.
    """

    size: int
    steps: tuple[tuple[int, tuple[int, ...]], ...]

    @classmethod
    def of(cls, size: int, edges: Iterable[tuple[int, int]]) -> SparseElimination:
        """Plan the elimination of the pattern with off-diagonal ``edges`` (i, j).

        Greedy minimum degree, ties broken by the lower index (deterministic): leaves
        first, so a chain or tree has no fill-in.
        """
        neighbours = {i: set() for i in range(size)}
        for i, j in edges:
            if i != j:
                neighbours[i].add(j)
                neighbours[j].add(i)
        remaining = set(range(size))
        steps = []
        while remaining:
            k = min(remaining, key=lambda v: (len(neighbours[v] & remaining), v))
            remaining.remove(k)
            later = tuple(sorted(neighbours[k] & remaining))
            for i in later:  # fill-in: the later neighbours of k become connected
                neighbours[i].update(j for j in later if j != i)
            steps.append((k, later))
        return cls(size, tuple(steps))


def entry_key(i: int, j: int) -> tuple[int, int]:
    """Key of entry (i, j) of a symmetric matrix stored by its upper triangle."""
    return (i, j) if i <= j else (j, i)


@dataclass(frozen=True)
class SparseFactors:
    """``L D L^T`` factors: ``pivots[k] = D_kk``, ``multipliers[(i, k)] = L_ik``."""

    pivots: Mapping[int, jax.Array]
    multipliers: Mapping[tuple[int, int], jax.Array]


def sparse_factor(plan: SparseElimination, entries: Mapping[tuple[int, int], jax.Array]):
    """Factorise the symmetric matrix with upper-triangle ``entries`` {(i, j): array}.

    Entries absent from ``entries`` are zero; every array has the same shape (the
    frequency and batch axes). Returns :class:`SparseFactors`.
    """
    a = dict(entries)
    pivots, multipliers = {}, {}
    for k, later in plan.steps:
        pivots[k] = a[(k, k)]
        inverse = 1.0 / pivots[k]
        for i in later:
            multipliers[(i, k)] = a[entry_key(i, k)] * inverse
        for position, i in enumerate(later):
            for j in later[position:]:
                update = multipliers[(i, k)] * a[entry_key(k, j)]
                key = entry_key(i, j)
                a[key] = a[key] - update if key in a else -update
    return SparseFactors(pivots, multipliers)


def sparse_solve(
    plan: SparseElimination, factors: SparseFactors, rhs: Mapping[int, jax.Array]
) -> dict[int, jax.Array]:
    """``x = A^-1 b`` from the factors, for ``b`` given as {row: array} (absent rows 0).

    Returns {row: array} for every row (a structurally zero row of ``x`` is absent).
    """
    y = dict(rhs)
    for k, later in plan.steps:  # L y = b
        if k in y:
            for i in later:
                update = factors.multipliers[(i, k)] * y[k]
                y[i] = y[i] - update if i in y else -update
    x = {}
    for k, later in reversed(plan.steps):  # D L^T x = y
        value = y[k] / factors.pivots[k] if k in y else None
        for i in later:
            if i in x:
                update = factors.multipliers[(i, k)] * x[i]
                value = -update if value is None else value - update
        if value is not None:
            x[k] = value
    return x
