"""Reference optima: the best cost known for each (model, bundled dataset) pair.

``python -m seatfit.benchmarks.reference [--starts 256] [--budget 1024] [--seeds 0,1]``
fits every bundled model to every bundled dataset (seat-to-head curve, the default
protocol's problem) with a heavy search: ``--budget`` design starts per seed in
rounds of ``--starts`` (the search stops early only once 3 independent starts confirm
the best), the 2dof optima embedded as extra starts of the models that contain it
(``fitting/_nesting.py``), for each seed of ``--seeds``. It writes, atomically,
``benchmarks/reference_optima.json``: per pair the lowest cost found, the seed that
found it, how many independent starts reached it, and the settings, versions and
data hash, so that the default protocol can be checked against it.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from seatfit import datasets, models
from seatfit._io import write_text
from seatfit.fitting import build_problem
from seatfit.fitting._fit import dataset_record, fit_problem
from seatfit.fitting._nesting import containment, nested_starts
from seatfit.fitting._versions import package_versions
from seatfit.results import json_ready

OUT = Path(__file__).resolve().parent / "reference_optima.json"
SCHEMA = "seatfit.reference_optima"


def reference(starts: int, budget: int, seeds, log=print) -> dict:
    """Every (model, dataset) pair's best cost over ``seeds`` (see the module)."""
    pairs = []
    for name in datasets.available():
        data = datasets.load(name)
        done = {}
        for model_name in models.available():  # by DOF: 2dof first, for the nesting
            model = models.load(model_name)
            problem = build_problem(model, data, responses=("stht",))
            best = None
            started = time.perf_counter()
            for seed in seeds:
                extra = [
                    nested_starts(done[o][seed], models.load(o), model, problem.parameters, 4)
                    for o in done
                    if containment(models.load(o), model)
                ]
                result = fit_problem(
                    problem,
                    starts=starts,
                    budget=budget,
                    seed=seed,
                    method="lm",
                    bootstrap=0,
                    options=None,
                    dataset_info=dataset_record(data, problem),
                    run_info={"preset": None, "refine": None, "total_mass_kg": None},
                    extra=np.vstack(extra) if extra else None,
                )
                done.setdefault(model_name, {})[seed] = result
                m = result.multistart
                cost = float(m.cost[m.best_index])
                if best is None or cost < best["cost"]:
                    best = {
                        "cost": cost,
                        "seed": seed,
                        "confirmations": m.confirmations,
                        "runs": int(m.cost.size),
                    }
            best["seconds"] = time.perf_counter() - started
            best.update(model=model_name, dataset=name, sha256=problem.data_sha256)
            log(f"{name:16s} {model_name:6s} {best['cost']:.9g} ({best['confirmations']} confirm)")
            pairs.append(best)
    return {
        "schema": SCHEMA,
        "schema_version": 1,
        "command": "python -m seatfit.benchmarks.reference "
        f"--starts {starts} --budget {budget} --seeds {','.join(map(str, seeds))}",
        "responses": ["stht"],
        "pairs": pairs,
        "versions": package_versions(),
    }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m seatfit.benchmarks.reference", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--starts", type=int, default=256, help="starts per round")
    parser.add_argument("--budget", type=int, default=1024, help="design starts per seed")
    parser.add_argument("--seeds", default="0,1", help="comma-separated seeds")
    parser.add_argument("--out", type=Path, default=OUT, help=f"JSON file (default {OUT})")
    args = parser.parse_args(argv)
    try:
        seeds = [int(s) for s in args.seeds.split(",") if s.strip()]
    except ValueError:
        parser.error(f"--seeds takes comma-separated integers, got {args.seeds!r}")
    doc = reference(args.starts, args.budget, seeds)
    write_text(args.out, json.dumps(json_ready(doc), indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
