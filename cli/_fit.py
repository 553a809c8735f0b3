"""``seatfit fit DATA MODEL ... --out DIR``: fit one model, print the report, save it.

Several DATA with ``--shared PATTERN``: one joint fit (``cli/_joint.py``)."""

from __future__ import annotations

import argparse
from typing import NamedTuple

from seatfit._errors import FitError
from seatfit.cli._options import add_data, add_fit_workers, add_out_folder
from seatfit.cli._progress import ProgressBar

METHODS = ("lm", "secant", "lmfit", "scipy", "de")


def add_fit_options(parser: argparse.ArgumentParser, *, bootstrap: bool = True) -> None:
    """Options of the default protocol, shared by ``fit`` and ``rank`` (without
    ``--bootstrap`` when ``bootstrap`` is false)."""
    parser.add_argument(
        "--response",
        default="stht",
        help="comma-separated curves to fit: stht, tr_<segment>, apparent_mass, impedance, "
        "or <key>_phase (default: stht)",
    )
    parser.add_argument("--preset", default=None, help="starting parameter set (default set)")
    parser.add_argument(
        "--refine",
        type=float,
        default=None,
        metavar="SD",
        help="Gaussian prior on log-parameters around the preset, SD in log units",
    )
    parser.add_argument(
        "--free",
        action="append",
        default=[],
        metavar="PATTERN",
        help="free parameters matching this glob, e.g. 'm_*' (repeatable)",
    )
    parser.add_argument(
        "--fix",
        action="append",
        default=[],
        metavar="PATTERN",
        help="fix parameters matching this glob (repeatable)",
    )
    parser.add_argument(
        "--total-mass",
        type=float,
        default=None,
        metavar="KG",
        help="total seated mass for the default set, kg (default 60)",
    )
    add_search_options(parser)
    # The library's METHODS and PROTOCOL_METHOD, written out: building the options must
    # not import the engine (tests/test_cli_help.py checks that they agree).
    parser.add_argument(
        "--method",
        choices=METHODS,
        default="lm",
        help="local least-squares method (default lm; docs/fitting.md#methods)",
    )
    parser.add_argument("--fmin", type=float, default=None, metavar="HZ", help="lowest frequency")
    parser.add_argument("--fmax", type=float, default=None, metavar="HZ", help="highest frequency")
    if bootstrap:
        parser.add_argument(
            "--bootstrap",
            type=int,
            default=0,
            metavar="N",
            help="residual-resampling bootstrap replicates (default 0)",
        )


class Budget(NamedTuple):
    """``--budget``: starts (``runs``) or seconds, the other None."""

    runs: int | None
    seconds: float | None


NO_BUDGET = Budget(None, None)


def budget_value(text: str) -> Budget:
    """``--budget N`` (starts) or ``--budget Ns`` (seconds); anything else is one line
    from argparse (exit 2)."""
    value = text.strip()
    try:
        return Budget(None, float(value[:-1])) if value.endswith("s") else Budget(int(value), None)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"'{text}' is neither a number of starts (e.g. 1536) nor of seconds (e.g. 90s)"
        ) from None


def add_search_options(parser: argparse.ArgumentParser) -> None:
    """``--starts``, ``--budget`` and ``--seed`` of the global search."""
    parser.add_argument(
        "--starts", type=int, default=64, help="starts per search round (default 64)"
    )
    parser.add_argument(
        "--budget",
        type=budget_value,
        default=NO_BUDGET,
        metavar="N|Ns",
        help="most starts in all (N), or seconds of search (Ns, e.g. 90s: rounds go on "
        "until one ends after that time): rounds go on until 3 independent paths confirm "
        "the best cost or the budget is spent (default 24 rounds; --budget equal to "
        "--starts: one round); then the best end point's series swaps and bound flips run "
        "outside the budget (3 times at most, each run both ways: polished straight and by "
        "LM; none when N is 1). A fit that its time budget ended is repeated exactly by "
        "--budget with the starts it made (its report says how many)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the start design")


def check_search_options(args: argparse.Namespace) -> None:
    """``--starts`` and ``--budget``, checked by the library before anything runs."""
    from seatfit.fitting._fit import search_budget

    search_budget(args.starts, args.budget.runs, args.budget.seconds)


def fit_options(args: argparse.Namespace) -> dict:
    """Keyword arguments of :func:`seatfit.fitting.fit` from parsed options (without
    ``bootstrap`` when the parser has no ``--bootstrap``)."""
    responses = tuple(r.strip() for r in args.response.split(",") if r.strip())
    if not responses:
        raise FitError("--response is empty", fix="e.g. --response stht,apparent_mass")
    check_search_options(args)
    if args.fmin is not None and args.fmax is not None and args.fmin >= args.fmax:
        raise FitError(f"--fmin ({args.fmin} Hz) must be below --fmax ({args.fmax} Hz)")
    options = dict(
        responses=responses,
        preset=args.preset,
        refine=args.refine,
        free=args.free or None,
        fix=args.fix or None,
        total_mass_kg=args.total_mass,
        starts=args.starts,
        budget=args.budget.runs,
        budget_s=args.budget.seconds,
        seed=args.seed,
        method=args.method,
        fmin_hz=args.fmin,
        fmax_hz=args.fmax,
    )
    if hasattr(args, "bootstrap"):
        options["bootstrap"] = args.bootstrap
    return options


HELP = "fit one model to a measured curve"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_data(
        parser,
        "data file (.csv, .mat, digitised .csv) or bundled dataset name; several with "
        "--shared for a joint fit",
    )
    parser.add_argument("model", help="model name (2dof, 4dof, 7dof, 11dof) or model .toml path")
    add_fit_options(parser)
    parser.add_argument(
        "--shared",
        action="append",
        default=[],
        metavar="PATTERN",
        help="joint fit of several DATA: parameters matching this glob are common to all, "
        "the others fitted per dataset, e.g. 'm_*' (repeatable; see docs/cohorts.md)",
    )
    add_fit_workers(parser)
    add_out_folder(parser)


def run(args: argparse.Namespace) -> int:
    from seatfit.fitting import fit

    if len(args.data) > 1 or args.shared:
        from seatfit.cli._joint import run_joint

        return run_joint(args)
    options = fit_options(args)
    result = fit(
        args.model,
        args.data[0],
        workers=args.workers,
        progress=ProgressBar(args.model).or_none(),
        **options,
    )
    if not result.success:
        raise FitError(
            f"no start converged ({result.message})",
            fix="try more --starts, a narrower band, or fewer free parameters; nothing written",
        )
    from seatfit.reports import write_fit  # matplotlib: imported once there is a result

    print(result.report())
    write_fit(result, args.out)
    print(f"\nwrote {args.out / 'fit.json'}, parameters.csv, fit.png and waterfall.png")
    return 0
