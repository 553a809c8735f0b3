"""``seatfit demo --out DIR``: rank the four bundled models on the bundled demo curve.

What ``make demo`` runs: ``seatfit rank demo --out DIR`` with the default protocol
(every output of ``seatfit rank``, ``DIR/report.html`` first of all), and, under
``DIR/simulated/``, each model simulated with its default set (60 kg): CSV curves,
segment transmissibility figure and schematic, and one figure comparing the
seat-to-head curves.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from seatfit.cli._fit import add_search_options, check_search_options
from seatfit.cli._options import (
    add_frequency_grid,
    add_holdout_bands,
    add_out_folder,
    add_workers,
    frequency_grid,
)

HELP = "rank the bundled models on the demo curve and write the report"
DESCRIPTION = (
    "Fit and rank the 2, 4, 7 and 11 DOF models on the bundled 'demo' "
    "seat-to-head curve (DIR/report.html), and simulate each model with its default "
    "parameter set (DIR/simulated/)."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_out_folder(parser)
    add_search_options(parser)
    add_holdout_bands(parser)
    add_frequency_grid(parser)
    add_workers(parser)


def run(args: argparse.Namespace) -> int:
    from seatfit import datasets, models
    from seatfit.cli._rank import rank_to_folder

    out = Path(args.out)
    frequency_hz = frequency_grid(args)
    check_search_options(args)
    simulated = simulate_models(out / "simulated", frequency_hz)
    ranking = rank_to_folder(
        datasets.load("demo"),
        out,
        models=[models.load(name) for name in models.available()],
        starts=args.starts,
        budget=args.budget.runs,
        budget_s=args.budget.seconds,
        seed=args.seed,
        holdout_bands=args.holdout_bands,
        workers=args.workers,
    )
    for path in simulated:
        print(path)
    print(f"best model on 'demo' by AICc: {ranking.best}")
    print(out / "report.html")
    return 0


def simulate_models(folder: Path, frequency_hz) -> list[Path]:
    """Every bundled model with its default set: curves, figures, schematic; the paths."""
    from seatfit import datasets, models, reports
    from seatfit.cli._simulate import response_columns, segment_figure

    written, heads = [], {}
    for name in models.available():
        model = models.load(name)
        columns = response_columns(model, model.default_parameters(), frequency_hz)
        heads[model.title.split(":")[0]] = (frequency_hz, columns["tr_head"])
        written.append(datasets.write_table(folder / f"{name}_simulated.csv", columns))
        figure = segment_figure(model, columns, "default parameters, 60 kg")
        written.append(reports.save_figure(figure, folder / f"{name}_segments.png"))
        written.append(
            reports.save_figure(reports.schematic_figure(model), folder / f"{name}_schematic.png")
        )
    figure = reports.seat_to_head_figure(
        heads, title="Seat-to-head transmissibility, default parameter sets (60 kg)"
    )
    written.append(reports.save_figure(figure, folder / "seat_to_head_comparison.png"))
    return written
