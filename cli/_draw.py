"""``seatfit draw MODEL --out FILE.png``: the model's schematic, to check its topology."""

from __future__ import annotations

import argparse

HELP = "draw a model's schematic (masses, springs, dampers, seat)"
DESCRIPTION = (
    "Draw a model as masses (boxes) joined by springs and dampers, with the "
    "seat at the bottom, so that its connectivity can be checked."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("model", metavar="MODEL", help="bundled model name or a model .toml file")
    parser.add_argument("--out", required=True, metavar="FILE.png", help="figure file to write")


def run(args: argparse.Namespace) -> int:
    from seatfit import models, reports

    model = models.load(args.model)
    reports.save_figure(reports.schematic_figure(model), args.out)
    return 0
