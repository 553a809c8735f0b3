"""``seatfit simulate MODEL``: a model's frequency responses as a CSV table (and a figure)."""

from __future__ import annotations

import argparse

import numpy as np

from seatfit._errors import ModelError
from seatfit._io import output_file
from seatfit.cli._options import (
    add_frequency_grid,
    add_model_parameters,
    frequency_grid,
    model_parameters,
)

HELP = "write a model's transmissibilities and apparent mass to CSV"
DESCRIPTION = (
    "Compute the transmissibility (modulus and phase) of every segment and "
    "the apparent mass of a model, one row per frequency."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_model_parameters(parser)
    add_frequency_grid(parser)
    parser.add_argument("--out", required=True, metavar="FILE.csv", help="CSV file to write")
    parser.add_argument(
        "--plot", metavar="FILE.png", help="also draw every segment's transmissibility"
    )


def response_columns(model, theta, frequency_hz: np.ndarray) -> dict[str, np.ndarray]:
    """The CSV columns, in order: ``frequency_hz``, then ``tr_<segment>`` and
    ``tr_<segment>_phase_deg`` per segment, then ``apparent_mass_kg`` and
    ``apparent_mass_phase_deg``. Phases are principal values in degrees (-180 to 180).
    """
    from seatfit import models

    keys = [f"tr_{segment}" for segment in model.segments]
    curves = models.curves_of(model, theta, frequency_hz, [*keys, "apparent_mass"])
    columns = {"frequency_hz": np.asarray(frequency_hz, dtype=float)}
    for key in keys:
        columns[key] = np.abs(curves[key])
        columns[f"{key}_phase_deg"] = np.degrees(np.angle(curves[key]))
    columns["apparent_mass_kg"] = np.abs(curves["apparent_mass"])
    columns["apparent_mass_phase_deg"] = np.degrees(np.angle(curves["apparent_mass"]))
    if not all(np.all(np.isfinite(c)) for c in columns.values()):
        raise ModelError(
            f"model '{model.name}': the response is not finite for these parameters",
            fix="keep every mass, stiffness and damping within physical ranges",
        )
    return columns


def segment_figure(model, columns: dict[str, np.ndarray], label: str):
    """The segment transmissibility figure of :func:`response_columns`' table."""
    from seatfit import reports

    modulus = np.column_stack([columns[f"tr_{s}"] for s in model.segments])
    return reports.segment_transmissibility_figure(
        model, columns["frequency_hz"], modulus, title=f"{model.title}\n({label})"
    )


def run(args: argparse.Namespace) -> int:
    from seatfit import datasets

    model, values = model_parameters(args)
    frequency_hz = frequency_grid(args)
    output_file(args.out)  # before the response is computed, as the figure's name below
    if args.plot:
        from seatfit import reports

        reports.figure_path(args.plot)  # a bad name is refused before the response is computed
    columns = response_columns(model, values, frequency_hz)
    if args.plot:
        label = f"{args.preset or 'default'} parameters" + (" with --set" if args.overrides else "")
        # The figure first: a figure that cannot be written leaves no table either.
        reports.save_figure(segment_figure(model, columns, label), args.plot)
    datasets.write_table(args.out, columns)
    return 0
