"""``seatfit synth MODEL``: a synthetic dataset with known truth, written as CSV or .mat."""

from __future__ import annotations

import argparse

from seatfit._errors import SeatfitError
from seatfit.cli._options import (
    add_frequency_grid,
    add_model_parameters,
    frequency_grid,
    model_parameters,
)

HELP = "write a synthetic dataset (model + noise) with its truth in the metadata"
DESCRIPTION = (
    "Simulate a model and add multiplicative log-normal noise per point "
    "(noise model in seatfit.datasets._synth); write a seatfit CSV plus its "
    "NAME.meta.toml (or a .mat file) with the true model, parameters, noise and seed."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_model_parameters(parser)
    parser.add_argument(
        "--noise", type=float, default=0.03, help="relative noise level (default 0.03 = 3 %%)"
    )
    parser.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    add_frequency_grid(parser)
    parser.add_argument(
        "--responses",
        default="stht,apparent_mass",
        help="comma-separated: stht, tr_<segment>, apparent_mass, impedance",
    )
    parser.add_argument("--name", default=None, help="dataset name (default synthetic_MODEL)")
    parser.add_argument("--out", required=True, metavar="FILE.csv", help="output .csv or .mat")


def run(args: argparse.Namespace) -> int:
    from seatfit import datasets

    model, values = model_parameters(args)
    keys = [key.strip() for key in args.responses.split(",") if key.strip()]
    if not keys:
        raise SeatfitError("--responses is empty", fix="e.g. --responses stht,apparent_mass")
    dataset = datasets.synthesize(
        model,
        values,
        frequency_grid(args, minimum_points=datasets.MIN_POINTS),
        responses=keys,
        noise=args.noise,
        seed=args.seed,
        name=args.name,
    )
    path = datasets.write(dataset, args.out)
    print(
        f"wrote {path} ({dataset.frequency_hz.size} points, {', '.join(dataset.keys())}; "
        f"noise {args.noise:g}, seed {args.seed})"
    )
    return 0
