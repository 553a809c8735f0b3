"""Body regions: the vocabulary shared by models with different segment lists.

``regions.toml`` names the finest body regions (with reference mass fractions) and
the coarser groups the bundled models use as segments. A model assigns each region to
one of its segments; :meth:`BodyRegions.part` resolves a body-part name (a region or
a group) to its regions, and :func:`part_weights` says how a model predicts it.
"""

from __future__ import annotations

import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from seatfit._errors import ModelError

REGIONS_FILE = Path(__file__).parent / "regions.toml"


@dataclass(frozen=True)
class BodyRegions:
    """The regions (name -> reference mass fraction) and named groups of regions."""

    mass_fractions: Mapping[str, float]
    groups: Mapping[str, tuple[str, ...]]

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(self.mass_fractions)

    def part(self, name: str) -> tuple[str, ...]:
        """The regions of a body part: ``(name,)`` for a region, a group's regions."""
        if name in self.mass_fractions:
            return (name,)
        if name in self.groups:
            return self.groups[name]
        raise ModelError(
            f"'{name}' is neither a body region nor a group of regions",
            where=str(REGIONS_FILE),
            fix=f"use one of: {', '.join((*self.names, *self.groups))}",
        )


@cache
def body_regions() -> BodyRegions:
    """The bundled vocabulary (``models/regions.toml``), validated."""
    with open(REGIONS_FILE, "rb") as f:
        data = tomllib.load(f)
    fractions = {name: float(entry["mass_fraction"]) for name, entry in data["regions"].items()}
    groups = {name: tuple(members) for name, members in data["groups"].items()}
    for name, members in groups.items():
        unknown = [m for m in members if m not in fractions]
        if name in fractions or unknown or len(set(members)) != len(members):
            raise ModelError(
                f"group '{name}' must be a new name listing distinct known regions",
                where=str(REGIONS_FILE),
            )
    return BodyRegions(mass_fractions=fractions, groups=groups)


def part_weights(
    segments: tuple[str, ...], segment_regions: tuple[tuple[str, ...], ...], part: str, model: str
) -> tuple[float, ...]:
    """Share ``a_j`` of each segment's mass that lies in body part ``part``, (n,).

    A part named like one of the model's segments is that segment (one-hot). Otherwise
    ``a_j`` is the reference mass of the part's regions held by segment ``j`` over the
    reference mass of all the regions segment ``j`` holds, so the part's motion is the
    centre-of-mass motion ``sum_j a_j m_j H_j / sum_j a_j m_j``; a part inside one
    segment moves with it.
    """
    if part in segments:
        return tuple(float(s == part) for s in segments)
    vocabulary = body_regions()
    if part not in vocabulary.mass_fractions and part not in vocabulary.groups:
        raise ModelError(
            f"model '{model}' has no segment '{part}', and '{part}' is neither a body region "
            "nor a group of regions",
            fix=f"use a segment ({', '.join(segments)}) or one of: "
            f"{', '.join((*vocabulary.names, *vocabulary.groups))}",
        )
    wanted = set(vocabulary.part(part))
    held = set().union(*segment_regions)
    missing = sorted(wanted - held)
    if missing:
        raise ModelError(
            f"model '{model}' has no segment '{part}' and none of its segments holds "
            f"region {', '.join(missing)}",
            fix="fit a curve of one of its segments, or give its segments a `regions` list",
        )
    fractions = vocabulary.mass_fractions
    return tuple(
        sum(fractions[r] for r in regions if r in wanted) / sum(fractions[r] for r in regions)
        if regions
        else 0.0
        for regions in segment_regions
    )
