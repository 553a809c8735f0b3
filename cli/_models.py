"""``seatfit models [--json]``: the bundled models, their parameters and presets."""

from __future__ import annotations

import argparse
import json

#: Version of the ``--json`` document; bumped on any incompatible change (docs/schemas.md).
SCHEMA_VERSION = 1


HELP = "list the bundled models, their parameters and presets"
DESCRIPTION = (
    "List the bundled models: degrees of freedom, segments, parameters "
    "(SI units, default values) and literature presets."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--json", action="store_true", help="print a JSON document (schema in docs/schemas.md)"
    )


def describe(model) -> dict:
    """The JSON description of one model (``schema_version`` 1, see docs/schemas.md)."""
    defaults = model.default_parameters()
    return {
        "name": model.name,
        "title": model.title,
        "dof": model.dof,
        "segments": list(model.segments),
        "regions": {s: list(r) for s, r in zip(model.segments, model.segment_regions, strict=True)},
        "links": [
            {
                "lower": link.lower,
                "upper": link.upper,
                "stiffness": link.stiffness_name,
                "damping": link.damping_name,
                "note": link.note,
            }
            for link in model.links
        ],
        "default_total_mass_kg": sum(defaults[m] for m in model.mass_names),
        "parameters": [
            {"name": name, "unit": model.parameter_units[name], "default": defaults[name]}
            for name in model.parameter_names
        ],
        "presets": [
            {
                "name": preset.name,
                "source": preset.source,
                "checked": preset.checked,
                "notes": preset.notes,
                "values": {name: preset.values[name] for name in model.parameter_names},
            }
            for preset in model.presets.values()
        ],
    }


def run(args: argparse.Namespace) -> int:
    from seatfit import models

    described = [describe(models.load(name)) for name in models.available()]
    if args.json:
        print(json.dumps({"schema_version": SCHEMA_VERSION, "models": described}, indent=2))
        return 0
    for entry in described:
        print(f"{entry['name']}: {entry['title']}")
        print(f"  segments ({entry['dof']}): {', '.join(entry['segments'])}")
        print(f"  parameters (default set, {entry['default_total_mass_kg']:g} kg seated mass):")
        width = max(len(p["name"]) for p in entry["parameters"])
        for p in entry["parameters"]:
            print(f"    {p['name']:<{width}}  {p['default']:>10.4g}  {p['unit']}")
        presets = [
            f"{p['name']} ({'checked' if p['checked'] else 'not checked'} against the source)"
            for p in entry["presets"]
        ]
        print(f"  presets: default{''.join(', ' + p for p in presets)}")
        print()
    return 0
