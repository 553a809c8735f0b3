"""Series swaps: the moves between an optimum and its near-copies across two links in series.

A segment held by exactly one link from below and carrying exactly one link above sits
between two spring-damper links in series. Were it massless, the order of the two links
would not matter at all; the bundled segments are light enough that the cost has
near-copies of each optimum with the two links' damping, stiffness or both exchanged.
On the demo curve the two lowest optima of 7 DOF differ only by which of the
diaphragm's two links carries the damping, and a local solver does not cross from one
to the other: a search can confirm the higher one by three independent paths while
the lower one lies one exchange away. So the search runs the swaps of its best end
point before it states its result (``_search.py``).
"""

from __future__ import annotations

import numpy as np


def series_swaps(links, free_names) -> tuple[tuple[tuple[int, int], ...], ...]:
    """Swap moves of a model, each a tuple of (i, j) free-coordinate pairs to exchange.

    For every segment with one link below and one above: their dampings, their
    stiffnesses, and both (three moves; fewer where a parameter is fixed). ``links``:
    the model's :class:`~seatfit.models.Link` objects; ``free_names``: the problem's
    free parameters, in the order of its internal coordinates.
    """
    index = {name: i for i, name in enumerate(free_names)}
    below: dict[str, list] = {}
    above: dict[str, list] = {}
    for link in links:
        below.setdefault(link.upper, []).append(link)
        above.setdefault(link.lower, []).append(link)
    moves = []
    for segment, held in below.items():
        carried = above.get(segment, [])
        if len(held) != 1 or len(carried) != 1:
            continue
        pairs = [
            (index[a], index[b])
            for a, b in (
                (held[0].damping_name, carried[0].damping_name),
                (held[0].stiffness_name, carried[0].stiffness_name),
            )
            if a in index and b in index
        ]
        moves += [(pair,) for pair in pairs]
        if len(pairs) == 2:
            moves.append(tuple(pairs))
    return tuple(moves)


def swapped(u: np.ndarray, moves) -> np.ndarray:
    """(len(moves), n) copies of the internal point ``u`` (n,), each with one move's
    coordinates exchanged."""
    out = np.repeat(np.asarray(u, np.float64)[None], len(moves), axis=0)
    for row, move in zip(out, moves, strict=True):
        for i, j in move:
            row[[i, j]] = row[[j, i]]
    return out
