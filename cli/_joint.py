"""``seatfit fit DATA1 DATA2 ... MODEL --shared PATTERN --out DIR``: one joint fit.

Writes what ``seatfit fit`` writes (``fit.json`` with ``extra.joint``,
``parameters.csv``, ``fit.png``, ``waterfall.png``) and prints the report and a table
of the goodness of fit and criteria per dataset and joint.
"""

from __future__ import annotations

import argparse

from seatfit._errors import FitError
from seatfit.cli._fit import fit_options
from seatfit.cli._progress import ProgressBar


def joint_table(result) -> str:
    """Per dataset and joint: points, free parameters, chi-square, AICc (Markdown)."""
    from seatfit.reports import format_number

    lines = [
        "| dataset | points | free parameters | chi-square | AIC | AICc | BIC |",
        "| :--- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    rows = [*result.extra["joint"]["datasets"], {"label": "joint", **result.criteria.to_dict()}]
    for r in rows:
        numbers = [format_number(r[c], "fixed", 2) for c in ("chi_square", "aic", "aicc", "bic")]
        lines.append(
            f"| {r['label']} | {r['points']} | {r['free_parameters']} | "
            + " | ".join(numbers)
            + " |"
        )
    return "\n".join(lines) + "\n"


def run_joint(args: argparse.Namespace) -> int:
    from seatfit.fitting import joint_fit

    options = fit_options(args)
    if options.pop("bootstrap", 0):
        raise FitError("--bootstrap is not offered for joint fits", fix="drop --bootstrap")
    result = joint_fit(
        args.model,
        args.data,
        shared=args.shared,
        workers=args.workers,
        progress=ProgressBar(args.model).or_none(),
        **options,
    )
    if not result.success:
        raise FitError(
            f"no start converged ({result.message})",
            fix="try more --starts, fewer free parameters or more shared; nothing written",
        )
    from seatfit.reports import write_fit  # matplotlib: imported once there is a result

    print(result.report())
    print()
    print(joint_table(result))
    write_fit(result, args.out)
    print(f"wrote {args.out / 'fit.json'}, parameters.csv, fit.png and waterfall.png")
    return 0
