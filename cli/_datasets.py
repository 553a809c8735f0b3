"""``seatfit datasets [--json]``: the bundled datasets and their provenance."""

from __future__ import annotations

import argparse
import json

HELP = "list the bundled datasets"
DESCRIPTION = (
    "List the bundled datasets: points, frequency band, responses, "
    "whether synthetic, and source. Load one with seatfit.datasets.load(NAME)."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--json", action="store_true", help="print a JSON list")


def describe(name: str) -> dict:
    """The listing entry of one bundled dataset (frequencies in Hz)."""
    from seatfit import datasets

    d = datasets.load(name)
    return {
        "name": name,
        "points": int(d.frequency_hz.size),
        "fmin_hz": float(d.frequency_hz[0]),
        "fmax_hz": float(d.frequency_hz[-1]),
        "responses": list(d.keys()),
        "synthetic": d.metadata.synthetic,
        "subjects": d.metadata.subjects,
        "source": d.metadata.source,
        "sha256": d.sha256(),
    }


def run(args: argparse.Namespace) -> int:
    from seatfit import datasets

    entries = [describe(name) for name in datasets.available()]
    if args.json:
        print(json.dumps(entries, indent=2))
        return 0
    width = max(len(e["name"]) for e in entries)
    for e in entries:
        kind = "synthetic" if e["synthetic"] else "not synthetic"
        print(
            f"{e['name']:<{width}}  {e['points']:>4} points  "
            f"{e['fmin_hz']:g}-{e['fmax_hz']:g} Hz  {', '.join(e['responses'])}  ({kind})"
        )
        print(f"{'':<{width}}  source: {e['source']}")
    return 0
