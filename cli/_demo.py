"""``seatfit demo --out DIR``: simulate the four bundled models with their default sets.

An interim demonstration for ``make demo`` until fitting and ranking exist: for every
model it writes the CSV curves, the segment transmissibility figure and the schematic,
and one figure comparing the seat-to-head curves.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from seatfit.cli._options import add_frequency_grid, frequency_grid


def register(subparsers) -> None:
    parser = subparsers.add_parser(
        "demo",
        help="simulate the bundled models and write their curves and figures",
        description="Simulate every bundled model with its default parameter set (60 kg) "
        "and write CSV curves, figures and schematics under DIR.",
    )
    parser.add_argument("--out", required=True, metavar="DIR", help="output folder")
    add_frequency_grid(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from seatfit import models, reports
    from seatfit.cli._simulate import response_columns, segment_figure, write_csv

    out = Path(args.out)
    frequency_hz = frequency_grid(args)
    written, heads = [], {}
    for name in models.available():
        model = models.load(name)
        columns = response_columns(model, model.default_parameters(), frequency_hz)
        heads[model.title.split(":")[0]] = (frequency_hz, columns["tr_head"])
        written.append(write_csv(out / f"{name}_simulated.csv", columns))
        figure = segment_figure(model, columns, "default parameters, 60 kg")
        written.append(reports.save_figure(figure, out / f"{name}_segments.png"))
        written.append(
            reports.save_figure(reports.schematic_figure(model), out / f"{name}_schematic.png")
        )
    figure = reports.seat_to_head_figure(
        heads, title="Seat-to-head transmissibility, default parameter sets (60 kg)"
    )
    written.append(reports.save_figure(figure, out / "seat_to_head_comparison.png"))
    for path in written:
        print(path)
    return 0
