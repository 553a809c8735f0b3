"""Crossovers: a start that joins two good end points link by link.

The low optima of the larger models on curves no model fits exactly differ from their
neighbours in a few places at once: 7 DOF's two lowest on the demo curve differ in the
visceral chain (which of its two series springs is stiff) and in which link of the
back path carries the damping. A hop moves every coordinate a little, a swap exchanges
two links' values; neither joins one end point's visceral chain to another's back
path. A crossover does: it takes each link's stiffness and damping together from one
parent or the other, so that parts of the body that two searches got right can meet
in one start. The search (``_search.py``) makes half of each hop round crossovers.

A crossover has two parents, so its runs are not independent evidence for either: it
starts a lineage of its own (``origin`` ``"cross"``) that does not confirm a best cost.
"""

from __future__ import annotations

import numpy as np

#: Chance that a link (its stiffness and damping together) is taken from the second
#: parent: half, so that a child is as far from either parent as from the other.
TAKE = 0.5


def link_groups(links, free_names) -> tuple[np.ndarray, ...]:
    """Internal-coordinate indices that a crossover moves together, (G,) arrays.

    One group per link (its stiffness and damping, where free); every other free
    coordinate (a mass) is a group of its own. ``links``: the model's
    :class:`~seatfit.models.Link` objects; ``free_names``: the problem's free
    parameters, in the order of its internal coordinates.
    """
    index = {name: i for i, name in enumerate(free_names)}
    groups, grouped = [], set()
    for link in links:
        members = [index[n] for n in (link.stiffness_name, link.damping_name) if n in index]
        if members:
            groups.append(np.array(members))
            grouped.update(members)
    groups += [np.array([i]) for i in range(len(free_names)) if i not in grouped]
    return tuple(groups)


def crossed(first: np.ndarray, second: np.ndarray, groups, rng) -> np.ndarray:
    """(n,) a child of the internal points ``first`` and ``second`` (n,): each group
    from ``second`` with chance :data:`TAKE`, else from ``first``; at least one group
    from each, where there are two groups, so the child is neither parent."""
    take = rng.random(len(groups)) < TAKE
    if len(groups) > 1 and take.all():
        take[rng.integers(len(groups))] = False
    if not take.any():
        take[rng.integers(len(groups))] = True
    child = np.array(first, np.float64)
    for group, from_second in zip(groups, take, strict=True):
        if from_second:
            child[group] = second[group]
    return child
