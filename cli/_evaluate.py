"""``seatfit evaluate DATA MODEL[:PRESET] ... --out DIR``: given parameters, no fitting.

Every goodness-of-fit measure and information criterion of each parameter set on the
data (``seatfit.fitting._evaluate``): a model's default set or a preset, with
``--set`` overrides, or the parameters of a saved fit (``--values fit.json``, e.g. one
subject's fit applied to another subject). Writes ``DIR/evaluation.{csv,md,tex,json}``
(the columns of ``seatfit rank``'s table) and ``DIR/comparison.png`` / ``.svg`` (the
data and every parameter set's curve, one panel each).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from seatfit._errors import FitError
from seatfit.cli._options import add_out_folder, add_overrides, parameter_overrides

HELP = "goodness of fit of given parameter sets on data (no fitting)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "data", help="data file (.csv, .mat, digitised .csv) or bundled dataset name"
    )
    parser.add_argument(
        "models",
        nargs="*",
        metavar="MODEL[:PRESET]",
        help="model name or .toml path, optionally with a preset (e.g. 4dof:wan_schimmels_1995)",
    )
    add_overrides(parser, "override a parameter (SI units) of every MODEL that has it (repeatable)")
    parser.add_argument(
        "--values",
        action="append",
        default=[],
        type=Path,
        metavar="FIT.json",
        help="also evaluate the parameters of a saved fit (repeatable)",
    )
    parser.add_argument(
        "--response",
        default="stht",
        help="comma-separated curves to assess (as seatfit fit --response; default stht)",
    )
    parser.add_argument(
        "--criterion", default="aicc", help="row order: aicc (default), aic, bic or fit"
    )
    parser.add_argument(
        "--total-mass",
        type=float,
        default=None,
        metavar="KG",
        help="total seated mass of the default sets, kg (default 60)",
    )
    parser.add_argument("--fmin", type=float, default=None, metavar="HZ", help="lowest frequency")
    parser.add_argument("--fmax", type=float, default=None, metavar="HZ", help="highest frequency")
    add_out_folder(parser)


def parameter_sets(args) -> list:
    """The parameter sets named on the command line, ``--set`` applied (each name must
    belong to at least one MODEL)."""
    from seatfit.fitting import parameter_set
    from seatfit.fitting._evaluate import _has_preset
    from seatfit.fitting._fit import resolve_model

    overrides = parameter_overrides(args.overrides)
    specs = list(args.models)
    loaded = [resolve_model(s.rpartition(":")[0] if _has_preset(s) else s) for s in specs]
    for name in overrides:
        if not any(name in m.parameter_names for m in loaded):
            raise FitError(
                f"--set {name}: no MODEL given has a parameter '{name}'",
                fix="see `seatfit models` for the names of each model's parameters",
            )
    sets = []
    for spec, model in zip(specs, loaded, strict=True):
        own = {n: v for n, v in overrides.items() if n in model.parameter_names}
        sets.append(parameter_set(spec, overrides=own, total_mass_kg=args.total_mass))
    sets += [parameter_set(path) for path in args.values]
    if not sets:
        raise FitError(
            "nothing to evaluate", fix="name a MODEL[:PRESET] (e.g. 4dof) or give --values fit.json"
        )
    return sets


def write_evaluation(evaluation, folder: Path) -> list[Path]:
    """``evaluation.{csv,md,tex,json}`` and ``comparison.{png,svg}`` in ``folder``."""
    from seatfit._io import write_bytes, write_text
    from seatfit.reports import (
        comparison_figure,
        figure_files,
        ranking_csv,
        ranking_latex,
        ranking_markdown,
    )
    from seatfit.reports._tables import evaluation_caption

    caption = evaluation_caption(evaluation)
    figure = comparison_figure(
        evaluation,
        title=f"Given parameter sets on '{evaluation.dataset.get('name', '')}' (not fitted)",
        curve_label="model",
    )
    written = [
        write_text(folder / "evaluation.csv", ranking_csv(evaluation)),
        write_text(folder / "evaluation.md", ranking_markdown(evaluation, caption)),
        write_text(folder / "evaluation.tex", ranking_latex(evaluation, caption)),
        evaluation.save(folder / "evaluation.json"),
    ]
    for fmt, data in figure_files(figure).items():
        written.append(write_bytes(folder / f"comparison.{fmt}", data))
    return written


def run(args: argparse.Namespace) -> int:
    from seatfit.fitting import evaluate
    from seatfit.reports import ranking_markdown
    from seatfit.reports._tables import evaluation_caption

    responses = tuple(r.strip() for r in args.response.split(",") if r.strip())
    if not responses:
        raise FitError("--response is empty", fix="e.g. --response stht")
    evaluation = evaluate(
        args.data,
        parameter_sets(args),
        responses=responses,
        criterion=args.criterion,
        fmin_hz=args.fmin,
        fmax_hz=args.fmax,
    )
    write_evaluation(evaluation, args.out)
    print(ranking_markdown(evaluation, evaluation_caption(evaluation)))
    print(f"wrote {args.out / 'evaluation.csv'}, .md, .tex, .json and comparison.png/.svg")
    return 0
