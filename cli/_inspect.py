"""``seatfit inspect FILE``: validate a data file (or a bundled dataset) and summarise it."""

from __future__ import annotations

import argparse

HELP = "check a data file and print its summary"
DESCRIPTION = (
    "Read and validate a data file (.csv, .txt, .tsv, .dat, .mat) or a "
    "bundled dataset by name; print its points, band, responses and metadata, or "
    "the first problem found (exit status 2). The file is only read."
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("file", metavar="FILE", help="data file, or a bundled dataset name")
    parser.add_argument(
        "--digitised-key",
        default="stht",
        metavar="KEY",
        help="response in the y column of a headerless two-column export (default stht)",
    )


def run(args: argparse.Namespace) -> int:
    from seatfit import datasets

    dataset = datasets.resolve(args.file, digitised_key=args.digitised_key)
    print(dataset.summary())
    return 0
