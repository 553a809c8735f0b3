"""``seatfit estimate RECORDING... --out FILE.csv``: curves from time-history recordings.

Transmissibility of every body part recorded (and the apparent mass from the seat
force) against the seat acceleration, by H1 or H2 with coherence and random error
(``seatfit.datasets._estimate``). Several recordings give their mean and SD, or with
``--each`` one file per recording in the folder ``--out`` (which ``seatfit rank`` then
takes as a folder of data files). Recordings are only read; nothing is written when a
recording or an option is wrong.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from seatfit._errors import DatasetError
from seatfit._io import output_file, output_folder

HELP = "estimate transmissibility and apparent-mass curves from recordings"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "recordings", nargs="+", metavar="RECORDING", help="recording file (.csv or .mat)"
    )
    parser.add_argument(
        "--out",
        required=True,
        type=Path,
        metavar="FILE.csv",
        help="dataset to write (.csv + .meta.toml, or .mat); with --each, a folder",
    )
    parser.add_argument("--estimator", choices=("h1", "h2"), default="h1", help="default h1")
    parser.add_argument(
        "--resolution",
        type=float,
        default=0.25,
        metavar="HZ",
        help="frequency resolution (segment length = sample rate / resolution), default 0.25",
    )
    parser.add_argument("--fmin", type=float, default=0.5, metavar="HZ", help="default 0.5")
    parser.add_argument("--fmax", type=float, default=20.0, metavar="HZ", help="default 20")
    parser.add_argument("--window", default="hann", help="scipy.signal window name (default hann)")
    parser.add_argument("--overlap", type=float, default=0.5, help="segment overlap (default 0.5)")
    parser.add_argument(
        "--detrend",
        choices=("linear", "constant", "none"),
        default="linear",
        help="detrending of each segment (default linear)",
    )
    parser.add_argument(
        "--coherence-min",
        type=float,
        default=0.0,
        metavar="G2",
        help="drop frequencies where a curve's coherence is below this (default 0: keep all)",
    )
    parser.add_argument(
        "--platform-mass",
        type=float,
        default=None,
        metavar="KG",
        help="mass of the seat plate above the force cell, cancelled from seat_force_n",
    )
    parser.add_argument(
        "--each", action="store_true", help="one dataset per recording in the folder --out"
    )
    parser.add_argument("--name", default=None, help="dataset name (default: from --out)")
    parser.add_argument(
        "--plot", type=Path, metavar="FILE.png", help="also draw modulus, phase and coherence"
    )


def _outputs(args, estimated) -> list[Path]:
    """The files to write, checked against the inputs (never overwritten)."""
    from seatfit.datasets._text import sidecar_path

    if args.each:
        names = [d.name for d in estimated]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise DatasetError(
                f"two recordings are named '{twice[0]}', so --each would write one file twice",
                fix="rename one of the files, or give each a different metadata name",
            )
        targets = [args.out / f"{name}.csv" for name in names]
    else:
        targets = [args.out]
    inputs = {Path(r).resolve() for r in args.recordings}
    inputs |= {sidecar_path(Path(r)).resolve() for r in args.recordings}
    for target in targets:
        for path in (target, sidecar_path(target)):
            if path.resolve() in inputs:
                raise DatasetError(
                    "the output would overwrite an input recording or its metadata",
                    where=str(path),
                    fix="choose another --out",
                )
    return targets


def run(args: argparse.Namespace) -> int:
    from seatfit import datasets
    from seatfit.datasets._estimate import combine_estimates

    if args.each and args.out.suffix.lower() in (".csv", ".mat"):
        raise DatasetError(
            f"with --each, --out names a folder, got '{args.out}'",
            fix="e.g. --out estimates/ (one CSV per recording)",
        )
    if args.each:
        output_folder(args.out)  # a folder that can be made, before the recordings are read
    if not args.each and args.out.suffix.lower() not in (".csv", ".mat"):
        raise DatasetError(
            f"--out must end in .csv or .mat, got '{args.out}'", fix="or add --each for a folder"
        )
    if not args.each:
        output_file(args.out)  # a file that can be written there, before the recordings are read
    if args.plot is not None:
        from seatfit.reports import figure_path

        figure_path(args.plot)  # refused before the recordings are read
    options = dict(
        estimator=args.estimator,
        resolution_hz=args.resolution,
        fmin_hz=args.fmin,
        fmax_hz=args.fmax,
        window=args.window,
        overlap=args.overlap,
        detrend=args.detrend,
        coherence_min=args.coherence_min,
        platform_mass_kg=args.platform_mass,
    )
    each = datasets.estimate(args.recordings, each=True, **options)
    name = args.name or args.out.stem
    if args.each:
        written = each
    elif len(each) == 1:
        written = (replace(each[0], metadata=replace(each[0].metadata, name=name)),)
    else:
        written = (combine_estimates(each, name=name),)
    targets = _outputs(args, written)
    for dataset, target in zip(written, targets, strict=True):
        datasets.write(dataset, target)
        print(
            f"wrote {target} ({dataset.frequency_hz.size} points, "
            f"{dataset.frequency_hz[0]:g}-{dataset.frequency_hz[-1]:g} Hz; "
            f"{', '.join(dataset.keys())})"
        )
    if args.plot is not None:
        from seatfit.reports import estimate_figure, save_figure

        save_figure(estimate_figure(each if args.each else written), args.plot)
        print(f"wrote {args.plot}")
    return 0
