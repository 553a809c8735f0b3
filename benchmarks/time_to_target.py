"""Time to target: how long each method takes to reach the best cost known, with 95 % probability.

``python -m seatfit.benchmarks.time_to_target [--models 4dof,7dof,11dof]
[--datasets demo,iso5982_stht_mean] [--seeds 0,1,2,3,4] [--starts 64] [--de-seeds 0,1]``
fits the seat-to-head modulus of every dataset with every model (seatfit's default
problem, ``fitting.build_problem``), by three methods side by side in one process:

- ``seatfit``: the default ``fit`` once per seed (``hit_rate.seed_runs``); a run is one
  fit, its seconds the median after the first (which pays the compilation).
- ``lmfit``: ``lmfit.minimize(method="leastsq")`` (numpy residual, forward differences,
  the protocol's LM tolerances: ``_baselines.fit_lmfit``) from each of the first
  ``--starts`` points of seatfit's own design (seed 0: the starting set, then the mixed
  design); a run is one start.
- ``de``: ``scipy.optimize.differential_evolution`` (SciPy's defaults, seeded) on the
  cost over the same box, polished by ``least_squares`` (``_baselines.fit_de``); a run
  is one seed.

The target of a pair is the lowest of its reference cost (``reference.py``'s file, where
there is one) and every run of every method; a run *reaches* it within
:data:`~seatfit.fitting._search.BEST_RTOL` (relative). A method whose runs reach it
with probability ``p`` (the fraction of its runs that did) needs
``n95 = ceil(ln 0.05 / ln(1 - p))`` independent runs to reach it at least once with
probability 0.95 (one run when ``p = 1``), i.e. ``n95`` times its median seconds per
run. That is an extrapolation from the runs measured (their number is in the JSON);
where no run reached the target the time is only bounded below (more than all the
runs made) and is reported as such. The JSON (``benchmarks/results/time_to_target-<UTC
time>.json``, schema ``seatfit.time_to_target`` version 1) holds every run and per pair
each method's summary; a table is printed.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time

import numpy as np

from seatfit import datasets, fitting, models
from seatfit.benchmarks import _report
from seatfit.benchmarks._baselines import fit_de, fit_lmfit
from seatfit.benchmarks._options import parse_seeds
from seatfit.benchmarks._problems import bench_from
from seatfit.benchmarks.hit_rate import (
    add_arguments,
    checked,
    reaches,
    seconds_after_first,
    seed_runs,
    write,
)
from seatfit.fitting._fit import PROTOCOL_OPTIONS
from seatfit.fitting._search import BEST_RTOL, start_design

SCHEMA = "seatfit.time_to_target"
#: Probability of reaching the target that the times are quoted for.
PROBABILITY = 0.95
METHODS = ("seatfit", "lmfit", "de")


def tolerances() -> dict:
    """The protocol's LM stopping rules (``PROTOCOL_OPTIONS``), which the baselines get."""
    o = PROTOCOL_OPTIONS
    return {"max_iterations": o.max_iterations, "ftol": o.ftol, "xtol": o.xtol, "gtol": o.gtol}


def runs_for(reached: int, runs: int, probability: float = PROBABILITY) -> int | None:
    """Independent runs needed to reach the target at least once with ``probability``,
    from ``reached`` of ``runs`` measured; None when none reached it (no estimate)."""
    if reached == 0:
        return None
    p = reached / runs
    if p == 1.0:
        return 1
    return math.ceil(math.log(1.0 - probability) / math.log(1.0 - p))


def method_summary(runs: list[dict], target: float, seconds_per_run: float) -> dict:
    """One method's hit rate and time to the target (see the module); marks each run
    ``reached`` (in place)."""
    for r in runs:
        r["reached"] = reaches(r["cost"], target)
    reached = sum(r["reached"] for r in runs)
    needed = runs_for(reached, len(runs))
    return {
        "runs": len(runs),
        "reached": reached,
        "hit_rate": reached / len(runs),
        "best": min(r["cost"] for r in runs),
        "seconds_per_run": seconds_per_run,
        "runs_for_95": needed,
        "seconds_to_95": (len(runs) if needed is None else needed) * seconds_per_run,
        "estimate": "lower bound: never reached" if needed is None else "from the hit rate",
    }


def lmfit_runs(bench, starts: int) -> list[dict]:
    """``lmfit`` from each of the first ``starts`` points of seatfit's design (seed 0)."""
    problem = bench.problem
    params = problem.parameters
    lo, hi = params.internal_bounds()
    design = np.clip(params.to_internal(start_design(problem, starts, 0)), lo, hi)
    runs = []
    for index, u0 in enumerate(design):
        started = time.perf_counter()
        run = fit_lmfit(bench, u0, tolerances())
        runs.append(_run("lmfit", index, run, time.perf_counter() - started))
    return runs


def de_runs(bench, seeds) -> list[dict]:
    """Differential evolution polished by ``least_squares``, once per seed."""
    runs = []
    for seed in seeds:
        started = time.perf_counter()
        run = fit_de(bench, seed, tolerances())
        runs.append(_run("de", seed, run, time.perf_counter() - started))
    return runs


def _run(method: str, index: int, run, seconds: float) -> dict:
    return {
        "method": method,
        "index": index,
        "cost": run.cost,
        "nfev": run.nfev,
        "success": run.success,
        "seconds": seconds,
    }


def pair(model: str, name: str, seeds, starts: int, de_seeds, known: float | None) -> dict:
    """Every method's runs on one (model, dataset) pair, and their summaries."""
    mine = [{**r, "method": "seatfit", "index": r["seed"]} for r in seed_runs(model, name, seeds)]
    bench = bench_from(fitting.build_problem(models.load(model), datasets.load(name)))
    runs = {"seatfit": mine, "lmfit": lmfit_runs(bench, starts), "de": de_runs(bench, de_seeds)}
    best = min(r["cost"] for method in runs.values() for r in method)
    target = best if known is None else min(known, best)
    seconds = {
        "seatfit": seconds_after_first(mine),
        "lmfit": statistics.median(r["seconds"] for r in runs["lmfit"]),
        "de": statistics.median(r["seconds"] for r in runs["de"]),
    }
    return {
        "model": model,
        "dataset": name,
        "target": target,
        "target_from": "reference" if target == known else "these runs",
        "methods": {m: method_summary(runs[m], target, seconds[m]) for m in METHODS},
        "runs": [r for m in METHODS for r in runs[m]],
    }


def document(models_, names, seeds, starts, de_seeds, reference=None, log=print) -> dict:
    """The JSON document of every pair (see the module); ``reference``: (model,
    dataset) -> cost."""
    reference = reference or {}
    pairs = []
    for name in names:
        for model in models_:
            pairs.append(pair(model, name, seeds, starts, de_seeds, reference.get((model, name))))
            log(table([pairs[-1]], header=not pairs[:-1]))
    return {
        "schema": SCHEMA,
        "schema_version": 1,
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "rtol": BEST_RTOL,
        "probability": PROBABILITY,
        "settings": {
            "seeds": list(seeds),
            "lmfit_starts": starts,
            "de_seeds": list(de_seeds),
            "tolerances": tolerances(),
        },
        "machine": _report.machine(),
        "pairs": pairs,
    }


def table(pairs: list[dict], header: bool = True) -> str:
    """A markdown table: per pair and method, the hit rate, seconds per run and the
    time to the target with 95 % probability."""
    lines = []
    if header:
        lines += [
            "| dataset | model | target | method | reached | s per run | time to 95 % |",
            "|---|---|---|---|---|---|---|",
        ]
    for p in pairs:
        for method in METHODS:
            s = p["methods"][method]
            to95 = f"{s['seconds_to_95']:.3g} s"
            if s["runs_for_95"] is None:
                to95 = f"> {to95} (not reached)"
            elif s["runs_for_95"] > s["runs"]:
                to95 += f" ({s['runs_for_95']} runs, extrapolated)"
            lines.append(
                f"| {p['dataset']} | {p['model']} | {p['target']:.9g} | {method} | "
                f"{s['reached']} of {s['runs']} | {s['seconds_per_run']:.3g} | {to95} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m seatfit.benchmarks.time_to_target", description=__doc__.splitlines()[0]
    )
    add_arguments(parser, datasets_default="demo,iso5982_stht_mean")
    parser.add_argument("--starts", type=int, default=64, help="lmfit starts (seatfit's design)")
    parser.add_argument("--de-seeds", default="0,1", help="differential evolution's seeds")
    args = parser.parse_args(argv)
    de_seeds = parse_seeds(parser, "--de-seeds", args.de_seeds)
    if args.starts < 1:
        parser.error(f"--starts must be at least 1, got {args.starts}")
    models_, names, seeds, known = checked(parser, args)
    log = lambda text: print(text, flush=True)  # noqa: E731
    doc = document(models_, names, seeds, args.starts, de_seeds, known, log=log)
    print(f"wrote {write(doc, args.out, 'time_to_target')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
