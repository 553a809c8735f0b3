"""Bound flips: a coordinate that an optimum holds at one bound of the box, moved to the other.

On curves that no model fits exactly the larger models hold many parameters at a bound
of the search box: a link the data want rigid or absent. A link can be rigid by its
stiffness or by its damping, and nearly absent by either too, so such an optimum has
near-copies in other corners of the box: on the ISO 5982 curve the lowest optimum of
11 DOF known holds the neck's lower link at the lowest stiffness and the highest
damping, and the search's best in most seeds the same link at the highest stiffness;
the paths between them cross costs far higher, so no local move goes from one to the
other. Flipping the held coordinate to the opposite bound and polishing from there
(``_search.py``, 7.) reaches the other copy where it is lower.
"""

from __future__ import annotations

import numpy as np

#: A coordinate within this fraction of its box width of a bound is held there. The
#: engines clip to the box, so held coordinates sit on the bound to rounding; a
#: coordinate a millionth of the box away is not one the gradient pushes outward.
AT_BOUND = 1e-6


def bound_flips(u: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """(F, n) copies of the internal point ``u`` (n,), one per coordinate held at a bound
    of the box ``lo``, ``hi`` (n,), with that coordinate at the opposite bound. A
    coordinate without two finite, distinct bounds has no opposite bound to go to."""
    u, lo, hi = (np.asarray(a, np.float64) for a in (u, lo, hi))
    boxed = np.isfinite(lo) & np.isfinite(hi) & (hi > lo)
    tol = AT_BOUND * np.where(boxed, hi - lo, 0.0)
    low, high = u <= lo + tol, u >= hi - tol
    held = np.flatnonzero(boxed & (low | high))
    out = np.repeat(u[None], held.size, axis=0)
    out[np.arange(held.size), held] = np.where(low[held], hi[held], lo[held])
    return out
