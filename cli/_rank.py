"""``seatfit rank DATA [DATA ...] --out DIR``: fit every model order, rank them, report.

One dataset: ``DIR/ranking.{csv,md,tex,json}``, ``DIR/<model>/fit.json``,
``parameters.csv`` and ``fit.png``, ``DIR/figures/*.png|svg`` and ``DIR/report.html``.
Several datasets (files, folders of data files, glob patterns, bundled dataset or cohort
names; read by :func:`seatfit.datasets.resolve_many`): the same in ``DIR/<label>/`` for
each, plus ``DIR/summary.{csv,md}`` with the rank of each model on each dataset.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from seatfit._errors import FitError
from seatfit.cli._fit import add_fit_options, fit_options
from seatfit.cli._options import add_data, add_holdout_bands, add_out_folder, add_workers

DEFAULT_MODELS = "2dof,4dof,7dof,11dof"


HELP = "fit several model orders to the same data and rank them"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_data(
        parser,
        "data file (.csv, .mat, digitised export), bundled dataset or cohort name, a folder "
        "of data files, or a glob pattern",
    )
    add_models(parser)
    parser.add_argument(
        "--criterion",
        default="aicc",
        help="ranking criterion: aicc (default), aic, bic, holdout or fit",
    )
    add_holdout_bands(parser)
    add_fit_options(parser, bootstrap=False)
    add_workers(parser)
    add_out_folder(parser)


def add_models(parser: argparse.ArgumentParser) -> None:
    """``--models``: the models to fit, read by :func:`parse_models`."""
    parser.add_argument(
        "--models",
        default=DEFAULT_MODELS,
        help=f"comma-separated model names or .toml paths (default {DEFAULT_MODELS})",
    )


def parse_models(text: str) -> list:
    """The models named in ``--models``, loaded (an unknown name fails here, before any fit)."""
    from seatfit import models

    names = [n.strip() for n in text.split(",") if n.strip()]
    if not names:
        raise FitError("--models is empty", fix=f"e.g. --models {DEFAULT_MODELS}")
    loaded = [models.load(n) for n in names]
    seen = set()
    for model in loaded:
        if model.name in seen:
            raise FitError(f"--models names model '{model.name}' twice", fix="list each model once")
        seen.add(model.name)
    return loaded


def resolve_inputs(items: list[str]) -> dict:
    """{folder label: Dataset} for the datasets ``items`` name (files, folders of data
    files, glob patterns, bundled dataset and cohort names) by
    :func:`seatfit.datasets.resolve_many` (its labels; one dataset named twice is an
    error); the first file that fails to read is the command's error."""
    from seatfit.datasets import resolve_many

    inputs = resolve_many(items, strict=True)
    return {item.label: item.dataset for item in inputs}


def check_setup(datasets, models, options: dict) -> None:
    """Build every model's problem on every dataset (cheap, nothing is fitted), so that a
    response or pattern one model lacks fails before hours of fitting, not after."""
    from seatfit.fitting import build_problem

    protocol = {
        k: v
        for k, v in options.items()
        if k not in ("starts", "budget", "budget_s", "seed", "method", "responses")
    }
    for dataset in datasets:
        for model in models:
            build_problem(model, dataset, responses=options["responses"], **protocol)


def rank_to_folder(dataset, folder: Path, **options):
    """Rank the models on ``dataset`` and write the ranking folder
    (:func:`~seatfit.reports.write_ranking`), warning of a model that did not converge."""
    from seatfit.fitting import rank
    from seatfit.reports import write_ranking

    ranking = rank(dataset, **options)
    write_ranking(ranking, folder)
    for name, result in ranking.results.items():
        if not result.success:
            print(
                f"seatfit: warning: {name} on '{dataset.name}': no start converged "
                f"({result.message}); its row is reported as it stands",
                file=sys.stderr,
            )
    return ranking


def run(args: argparse.Namespace) -> int:
    from seatfit.reports import ranking_text, write_summary

    options = fit_options(args)
    models = parse_models(args.models)
    labelled = resolve_inputs(args.data)
    check_setup(labelled.values(), models, options)
    options.update(
        models=models,
        criterion=args.criterion,
        holdout_bands=args.holdout_bands,
        workers=args.workers,
    )
    out = Path(args.out)
    if len(labelled) == 1:
        (dataset,) = labelled.values()
        ranking = rank_to_folder(dataset, out, **options)
        print(ranking_text(ranking))
        print(
            f"wrote {out / 'report.html'}, ranking.csv/.md/.tex/.json (every column) "
            "and one folder per model"
        )
        return 0
    rankings = {}
    for label, dataset in labelled.items():
        if sys.stderr.isatty():
            print(f"ranking models on '{dataset.name}' ...", file=sys.stderr, flush=True)
        rankings[label] = rank_to_folder(dataset, out / label, **options)
    write_summary(out, rankings)
    print((out / "summary.md").read_text(encoding="utf-8"))
    print(f"wrote {len(rankings)} rankings under {out}/ and {out / 'summary.csv'}, summary.md")
    return 0
