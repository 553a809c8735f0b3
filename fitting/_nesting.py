"""Nested warm starts: a lower model order's optima as starts of a higher order.

A higher model *contains* a lower one, through the body regions, when

1. every higher segment lies within one lower segment (the higher one refines it);
2. the higher segments of each lower segment are connected by higher links among
   themselves (so that stiff links make them move as the lower segment's one mass);
3. between two lower nodes (segments or the seat) the higher model has links exactly
   where the lower model has one.

Then the lower model's parameters map to the higher model's: each lower mass split
over its higher segments in proportion to their start masses, each lower link's
``k`` and ``c`` split equally over the higher links it corresponds to, and the links
inside a lower segment stiff (at the top of their box), with their dampers at their
start values. With infinitely stiff inner links and the masses of that split the
higher model reproduces the lower model's curves exactly (``tests/test_nesting.py``).

Among the bundled models 2dof is contained in 4dof, 7dof and 11dof (with the masses
of the default split only in 11dof); 4dof and 7dof are not contained in 11dof nor 4dof
in 7dof (their lumps are not connected subgraphs of the finer model, condition 2).
The protocol's box (links within a factor 30 of the start) keeps the inner links
finite: chains of them in series stay compliant within 0.5-20 Hz, so an embedded
optimum is a good start of the higher search, not a point of equal cost, and no
higher cost is guaranteed below the lower one by construction.
"""

from __future__ import annotations

from collections import defaultdict

import numpy as np

from seatfit.models import SEAT, Model


def containment(lower: Model, higher: Model) -> dict | None:
    """How ``higher`` contains ``lower`` (conditions of the module), or None.

    Returns ``{"group": {higher segment: lower segment}, "links": {higher link index:
    lower link index or None (inside a lower segment)}}``.
    """
    owner = {}
    for segment, regions in zip(lower.segments, lower.segment_regions, strict=True):
        for region in regions:
            owner[region] = segment
    group = {}
    for segment, regions in zip(higher.segments, higher.segment_regions, strict=True):
        lumps = {owner.get(r) for r in regions}
        if len(lumps) != 1 or None in lumps:
            return None
        group[segment] = lumps.pop()
    group[SEAT] = SEAT
    lower_links = {frozenset((link.lower, link.upper)): i for i, link in enumerate(lower.links)}
    mapping, inside = {}, defaultdict(list)
    covered = set()
    for i, link in enumerate(higher.links):
        a, b = group[link.lower], group[link.upper]
        if a == b:
            mapping[i] = None
            inside[a].append((link.lower, link.upper))
            continue
        j = lower_links.get(frozenset((a, b)))
        if j is None:
            return None
        mapping[i] = j
        covered.add(j)
    if covered != set(lower_links.values()):
        return None
    for segment in lower.segments:
        members = [s for s in higher.segments if group[s] == segment]
        if not members or not _connected(members, inside[segment]):
            return None
    return {"group": {s: group[s] for s in higher.segments}, "links": mapping}


def _connected(nodes, edges) -> bool:
    reached, frontier = {nodes[0]}, [nodes[0]]
    while frontier:
        node = frontier.pop()
        for a, b in edges:
            for x, y in ((a, b), (b, a)):
                if x == node and y not in reached:
                    reached.add(y)
                    frontier.append(y)
    return reached == set(nodes)


def embed(lower: Model, higher: Model, lower_values: dict, higher_parameters) -> dict | None:
    """The higher model's values (SI, by name) that mimic ``lower_values``, or None.

    ``higher_parameters`` (the higher fit's Parameters) give the start masses that
    split a lower mass, the box top of the stiff links and the start dampers.
    """
    how = containment(lower, higher)
    if how is None:
        return None
    start = {p.name: p.value for p in higher_parameters}
    values = {}
    for segment in lower.segments:
        members = [s for s, g in how["group"].items() if g == segment]
        total = sum(start[f"m_{s}"] for s in members)
        for s in members:
            values[f"m_{s}"] = lower_values[f"m_{segment}"] * start[f"m_{s}"] / total
    shares = defaultdict(int)
    for j in how["links"].values():
        if j is not None:
            shares[j] += 1
    for i, link in enumerate(higher.links):
        j = how["links"][i]
        if j is None:
            values[link.stiffness_name] = higher_parameters[link.stiffness_name].upper
            values[link.damping_name] = start[link.damping_name]
        else:
            source = lower.links[j]
            values[link.stiffness_name] = lower_values[source.stiffness_name] / shares[j]
            values[link.damping_name] = lower_values[source.damping_name] / shares[j]
    return values


def is_exact(lower: Model, higher: Model, higher_parameters, lower_values: dict) -> bool:
    """Whether the embedding keeps every mass the higher fit holds fixed (rtol 1e-9)."""
    values = embed(lower, higher, lower_values, higher_parameters)
    if values is None:
        return False
    return all(
        p.vary or abs(values[p.name] - p.value) <= 1e-9 * abs(p.value)
        for p in higher_parameters
        if p.name.startswith("m_")
    )


def nested_starts(lower_result, lower: Model, higher: Model, higher_parameters, count: int):
    """(E, n_free) physical starts of the higher fit from the lower fit's best optima."""
    free = list(higher_parameters.free_names)
    fixed = lower_result.values
    rows = []
    for optimum in lower_result.multistart.optima(count):
        end = lower_result.multistart.final[optimum["index"]]
        values = dict(fixed)
        values.update(dict(zip(lower_result.free_names, end, strict=True)))
        embedded = embed(lower, higher, values, higher_parameters)
        if embedded is None:
            return np.empty((0, len(free)))
        rows.append([embedded[name] for name in free])
    return np.asarray(rows, dtype=np.float64).reshape(-1, len(free))
