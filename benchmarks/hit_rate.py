"""Hit rate of the default protocol: how often ``seatfit fit`` reaches the best cost known.

``python -m seatfit.benchmarks.hit_rate [--models 4dof,7dof,11dof] [--datasets demo]
[--seeds 0,1,2,3,4] [--budget RUNS]`` runs the default ``fit`` (seat-to-head curve, 64
starts per round, the default budget unless ``--budget`` gives another) of every model on
every dataset, once per seed, in one process (the first seed of a pair pays its
compilation). Per pair the target is the lowest cost
of ``benchmarks/reference_optima.json`` (``reference.py``) and of these runs; a run
*reaches* it when its best cost is within :data:`~seatfit.fitting._search.BEST_RTOL`
(relative) of it. A run is *falsely confirmed* when its search says confirmed (3
independent paths) at a cost that does not reach the target: the acceptance of the
global search asks for none. The JSON (``benchmarks/results/hit_rate-<UTC time>.json``,
schema ``seatfit.hit_rate`` version 1) holds the budget, every run (seed, best cost,
confirmations, seconds) and per pair the target, its source, the hit rate and the
false confirmations; a table is printed.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

from seatfit import datasets, models
from seatfit._io import write_text
from seatfit.benchmarks import _report
from seatfit.benchmarks._main import check_out
from seatfit.benchmarks._options import parse_names, parse_seeds
from seatfit.benchmarks.reference import OUT as REFERENCE
from seatfit.benchmarks.reference import reference_costs
from seatfit.fitting import fit
from seatfit.fitting._fit import default_budget
from seatfit.fitting._search import BEST_RTOL
from seatfit.results import json_ready

RESULTS = Path(__file__).resolve().parent / "results"
SCHEMA = "seatfit.hit_rate"
#: Starts per round of the fits measured (``fit``'s default).
STARTS = 64


def seed_runs(model: str, name: str, seeds, budget: int | None = None) -> list[dict]:
    """The default fit of ``model`` on bundled dataset ``name`` once per seed, with
    ``budget`` runs at most (None: the default): best cost, confirmations, runs and
    seconds of each."""
    data = datasets.load(name)
    runs = []
    for seed in seeds:
        started = time.perf_counter()
        m = fit(model, data, seed=seed, budget=budget).multistart
        runs.append(
            {
                "model": model,
                "dataset": name,
                "seed": seed,
                "cost": float(m.cost[m.best_index]),
                "confirmations": int(m.confirmations),
                "confirmed": bool(m.confirmed),
                "runs": int(m.cost.size),
                "seconds": time.perf_counter() - started,
            }
        )
    return runs


def seconds_after_first(runs: list[dict]) -> float:
    """Median seconds of the runs after the first (which pays the compilation); the
    first's own when it is the only one."""
    return statistics.median(r["seconds"] for r in (runs[1:] or runs))


def reaches(cost: float, target: float) -> bool:
    """Whether a run's best ``cost`` reaches ``target`` (within ``BEST_RTOL``, relative)."""
    return cost <= target * (1.0 + BEST_RTOL)


def pair_summary(runs: list[dict], known: float | None) -> dict:
    """One pair's target, hit rate and false confirmations (see the module); marks each
    run ``reached`` (in place). ``known``: the reference cost, or None."""
    best_run = min(r["cost"] for r in runs)
    target = best_run if known is None else min(known, best_run)
    for r in runs:
        r["reached"] = reaches(r["cost"], target)
    reached = sum(r["reached"] for r in runs)
    return {
        "model": runs[0]["model"],
        "dataset": runs[0]["dataset"],
        "target": target,
        "target_from": "reference" if target == known else "these runs",
        "reference": known,
        "reached": reached,
        "seeds": len(runs),
        "hit_rate": reached / len(runs),
        "falsely_confirmed": sum(r["confirmed"] and not r["reached"] for r in runs),
        "median_seconds_after_first": seconds_after_first(runs) if len(runs) > 1 else None,
    }


def hit_rates(models, names, seeds, reference=None, log=print, budget=None) -> dict:
    """The document of every (model, dataset) pair: its runs and summary;
    ``reference``: (model, dataset) -> cost; ``budget``: runs per fit at most (None:
    the default)."""
    reference = reference or {}
    runs, pairs = [], []
    for name in names:
        for model in models:
            mine = seed_runs(model, name, seeds, budget)
            pairs.append(pair_summary(mine, reference.get((model, name))))
            log(_line(pairs[-1]))
            runs += mine
    return {
        "schema": SCHEMA,
        "schema_version": 1,
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "rtol": BEST_RTOL,
        "budget": default_budget(STARTS) if budget is None else int(budget),
        "machine": _report.machine(),
        "pairs": pairs,
        "runs": runs,
    }


def _line(pair: dict) -> str:
    seconds = pair["median_seconds_after_first"]
    return (
        f"{pair['dataset']:16s} {pair['model']:6s} target {pair['target']:.9g} "
        f"({pair['target_from']}): reached {pair['reached']} of {pair['seeds']}, "
        f"falsely confirmed {pair['falsely_confirmed']}, "
        f"median {'-' if seconds is None else f'{seconds:.1f} s'} per fit after the first"
    )


def add_arguments(parser: argparse.ArgumentParser, datasets_default: str = "demo") -> None:
    """The options this tool shares with ``time_to_target``: which pairs, seeds,
    reference and output folder."""
    parser.add_argument("--models", default="4dof,7dof,11dof", help="comma-separated models")
    parser.add_argument(
        "--datasets", default=datasets_default, help="comma-separated bundled datasets"
    )
    parser.add_argument("--seeds", default="0,1,2,3,4", help="comma-separated seeds")
    parser.add_argument(
        "--reference",
        type=Path,
        default=None,
        help=f"reference optima (default {REFERENCE}, where it exists)",
    )
    parser.add_argument(
        "--out", type=Path, default=RESULTS, help=f"folder for the JSON (default {RESULTS})"
    )


def checked(parser: argparse.ArgumentParser, args) -> tuple[list, list, list, dict]:
    """Models, datasets, seeds and reference costs of :func:`add_arguments`' options,
    ``--out`` made: each mistake is one line and exit 2, before any fit."""
    seeds = parse_seeds(parser, "--seeds", args.seeds)
    models_ = parse_names(parser, "--models", args.models, models.available())
    names = parse_names(parser, "--datasets", args.datasets, datasets.available())
    reference = args.reference or (REFERENCE if REFERENCE.is_file() else None)
    try:
        known = reference_costs(reference) if reference else {}
    except ValueError as error:
        parser.error(
            f"--reference: {reference} is not a reference optima file ({error}); "
            "give the JSON that python -m seatfit.benchmarks.reference writes"
        )
    check_out(parser, args.out)
    return models_, names, seeds, known


def write(doc: dict, out: Path, prefix: str) -> Path:
    """``doc`` as ``<out>/<prefix>-<its UTC time>.json`` (atomically)."""
    stamp = doc["created_utc"].replace(":", "").replace("-", "")
    return write_text(out / f"{prefix}-{stamp}.json", json.dumps(json_ready(doc), indent=1) + "\n")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m seatfit.benchmarks.hit_rate", description=__doc__.splitlines()[0]
    )
    add_arguments(parser)
    parser.add_argument(
        "--budget",
        type=int,
        default=None,
        help=f"runs per fit at most (default {default_budget(STARTS)}; at least {STARTS})",
    )
    args = parser.parse_args(argv)
    if args.budget is not None and args.budget < STARTS:
        parser.error(
            f"--budget {args.budget} is less than one round of {STARTS} starts; "
            f"give at least {STARTS}"
        )
    models_, names, seeds, known = checked(parser, args)
    doc = hit_rates(models_, names, seeds, known, budget=args.budget)
    print(f"wrote {write(doc, args.out, 'hit_rate')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
