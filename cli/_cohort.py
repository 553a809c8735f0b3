"""``seatfit cohort DATA... --out DIR``: every dataset fitted with every model, summed up.

Writes ``DIR/<dataset>/<model>/fit.json`` (as ``seatfit fit`` writes it) and
``task.json`` as each fit finishes, then ``DIR/cohort.csv``, ``population.csv``,
``wins.csv``, ``errors.csv`` and the cohort page ``DIR/report.html``. Run it again to
resume: finished fits whose data and options match are kept. See docs/cohorts.md.
"""

from __future__ import annotations

import argparse
import os
import sys

from seatfit._environment import SCHEDULER_ENV
from seatfit.cli._fit import add_fit_options, fit_options
from seatfit.cli._options import add_data, add_out_folder, add_workers, in_flags
from seatfit.cli._progress import ProgressBar
from seatfit.cli._rank import add_models, parse_models

HELP = "fit every model to every dataset of a group; population statistics and wins"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_data(
        parser,
        "data files, folders of data files, glob patterns, bundled dataset names, or a "
        "bundled cohort (demo_subjects)",
    )
    add_models(parser)
    add_fit_options(parser)
    add_workers(parser)
    parser.add_argument(
        "--scheduler",
        default=None,
        metavar="ADDRESS",
        help=f"fit on this Dask distributed scheduler (default: ${SCHEDULER_ENV} if set, "
        "else local worker processes); needs seatfit[cluster]",
    )
    add_out_folder(parser)


def run(args: argparse.Namespace) -> int:
    from seatfit.fitting import cohort
    from seatfit.reports import wins_markdown, write_cohort_report

    options = fit_options(args)
    parse_models(args.models)  # an unknown or repeated name fails here, before any fit
    bar = ProgressBar("cohort")
    scheduler = args.scheduler or os.environ.get(SCHEDULER_ENV) or None
    result = cohort(
        args.data,
        out=args.out,
        models=[n.strip() for n in args.models.split(",") if n.strip()],
        workers=args.workers,
        scheduler=scheduler,
        progress=(lambda done, total: bar("fits", done, total)) if bar.active else None,
        **options,
    )
    report = write_cohort_report(result, args.out)
    print(wins_markdown(result))
    print(
        f"{len(result.results)} datasets x {len(result.models)} models: {result.fitted} fitted, "
        f"{result.reused} reused from {args.out}, {len(result.errors)} errors"
    )
    for error in result.errors:
        print(f"seatfit: warning: {error['dataset']}: {in_flags(error['error'])}", file=sys.stderr)
    print(f"wrote {report}, cohort.csv, population.csv, wins.csv, errors.csv")
    return 0
