"""Reference optima: the best cost known for each (model, bundled dataset) pair.

``python -m seatfit.benchmarks.reference [--starts 256] [--budget 1024] [--seeds 0,1]
[--models ...] [--datasets ...] [--method lm] [--confirmations 3]`` fits each model to
each bundled dataset (seat-to-head curve, the default protocol's problem) with a heavy
search by the local ``--method`` (default the protocol's): ``--budget`` runs per seed in
rounds of ``--starts`` (the search stops early once ``--confirmations`` independent
paths confirm the best and its swap round finds nothing lower; a number above the
budget runs all of it), the 2dof optima
embedded as extra starts of the models that contain it (``fitting/_nesting.py``), for
each seed of ``--seeds``. ``--table`` prints the file as a Markdown table and fits
nothing.

The file, ``benchmarks/reference_optima.json`` (schema ``seatfit.reference_optima``
version 3), is the best *known*: a run merges into it, and per pair the lower cost
stays (an equal one keeps the older entry), so heavy runs made at different times add
up. A pair's entry holds its cost, the parameter values (SI) it was reached at, so that
anyone can evaluate it again (:func:`cost_at`), the SHA-256 of the data, and the seed,
command and package versions of the search that found it; its ``searches`` list every
search merged into it, the ones that found no lower cost too (command, runs, seconds,
the best cost it reached, the independent paths that reached that cost (independent
lineages only, in searches before 2026-12-23: ``fitting/_search.py``), and when,
UTC), so the file says how hard each pair was searched. An entry whose data hash no
longer matches the bundled dataset is dropped, with a line saying so. The file is
written atomically.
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
from seatfit.benchmarks._main import check_out
from seatfit.benchmarks._options import parse_names, parse_seeds
from seatfit.fitting import METHODS, build_problem
from seatfit.fitting._fit import PROTOCOL_METHOD, dataset_record, fit_problem
from seatfit.fitting._nesting import containment, nested_starts
from seatfit.fitting._search import BEST_RTOL, REQUIRED_CONFIRMATIONS
from seatfit.fitting._versions import package_versions
from seatfit.results import json_ready

OUT = Path(__file__).resolve().parent / "reference_optima.json"
SCHEMA = "seatfit.reference_optima"
SCHEMA_VERSION = 3
#: The reference problem: the seat-to-head curve, as the default protocol fits it.
RESPONSES = ("stht",)
#: What every entry of the file holds, at least.
ENTRY_KEYS = ("model", "dataset", "cost", "values", "sha256", "seed", "command", "searches")
#: What every record of an entry's ``searches`` holds (``utc`` is null for the searches
#: made before schema 3, which did not record it).
SEARCH_KEYS = ("command", "runs", "seconds", "cost", "confirmations", "utc")


def reference_costs(path: Path) -> dict[tuple[str, str], float]:
    """(model, dataset) -> the reference cost, from a file this module wrote.

    Raises ValueError (with what is wrong) for a file that is not such a file."""
    try:
        doc = json.loads(path.read_text())
        return {(p["model"], p["dataset"]): float(p["cost"]) for p in doc["pairs"]}
    except (OSError, ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{type(error).__name__}: {error}") from None


def reference_problem(model_name: str, dataset_name: str):
    """The reference problem of a pair: the bundled dataset's seat-to-head curve."""
    return build_problem(models.load(model_name), datasets.load(dataset_name), responses=RESPONSES)


def cost_at(problem, values: dict[str, float]) -> float:
    """The cost (weighted residual sum of squares) at ``values`` (SI, every parameter
    of the problem's model)."""
    theta = np.array([values[n] for n in problem.parameters.names], dtype=float)
    r = np.asarray(problem.data_residual(theta))
    return float(r @ r)


def search_pair(problem, data, starts: int, budget: int, seed: int, extra, method: str, required):
    """One heavy search of ``problem`` by the local ``method``, ended early once
    ``required`` independent paths confirm its best: its :class:`FitResult`."""
    return fit_problem(
        problem,
        starts=starts,
        budget=budget,
        seed=seed,
        method=method,
        bootstrap=0,
        options=None,
        dataset_info=dataset_record(data, problem),
        run_info={"preset": None, "refine": None, "total_mass_kg": None},
        extra=extra,
        required=required,
    )


def reference(
    models_,
    names,
    starts: int,
    budget: int,
    seeds,
    method=PROTOCOL_METHOD,
    required=REQUIRED_CONFIRMATIONS,
    log=print,
):
    """Yield each (model, dataset) pair's best entry over ``seeds`` (see the module) as
    it is found, with this search as its one record of ``searches``; models run in DOF
    order, so that the 2dof optima seed the models containing it."""
    command = (
        "python -m seatfit.benchmarks.reference "
        f"--starts {starts} --budget {budget} --seeds {','.join(map(str, seeds))}"
        + ("" if method == PROTOCOL_METHOD else f" --method {method}")
        + ("" if required == REQUIRED_CONFIRMATIONS else f" --confirmations {required}")
    )
    order = [m for m in models.available() if m in models_]
    for name in names:
        data = datasets.load(name)
        done = {}
        for model_name in order:
            model = models.load(model_name)
            problem = build_problem(model, data, responses=RESPONSES)
            best = None
            started = time.perf_counter()
            runs = 0
            for seed in seeds:
                extra = [
                    nested_starts(done[o][seed], models.load(o), model, problem.parameters, 4)
                    for o in done
                    if o != model_name and containment(models.load(o), model)
                ]
                result = search_pair(
                    problem,
                    data,
                    starts,
                    budget,
                    seed,
                    np.vstack(extra) if extra else None,
                    method,
                    required,
                )
                done.setdefault(model_name, {})[seed] = result
                m = result.multistart
                runs += int(m.cost.size)
                cost = cost_at(problem, result.values)
                if best is None or cost < best["cost"]:
                    best = {
                        "cost": cost,
                        "values": dict(result.values),
                        "seed": seed,
                        "confirmations": m.confirmations,
                    }
            confirmations = best.pop("confirmations")
            best.update(
                model=model_name,
                dataset=name,
                sha256=problem.data_sha256,
                command=command,
                versions=package_versions(),
                searches=[
                    {
                        "command": command,
                        "runs": runs,
                        "seconds": time.perf_counter() - started,
                        "cost": best["cost"],
                        "confirmations": confirmations,
                        "utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                    }
                ],
            )
            log(f"{name:18s} {model_name:6s} {best['cost']:.10g} ({confirmations} confirm)")
            yield best


def merged(old: list[dict], new: list[dict], log=print) -> list[dict]:
    """Per pair the lower cost of ``old`` and ``new`` (an equal one keeps ``old``'s),
    with the ``searches`` of both; an old entry whose data hash differs from the
    bundled dataset's is dropped, its searches with it (they searched other data)."""
    best = {}
    for entry in old:
        key = (entry["model"], entry["dataset"])
        if key[1] not in datasets.available() or key[0] not in models.available():
            log(f"dropped {key}: no such bundled model or dataset")
            continue
        if entry["sha256"] != reference_problem(*key).data_sha256:
            log(f"dropped {key}: its data hash differs from the bundled dataset's")
            continue
        best[key] = entry
    for entry in new:
        key = (entry["model"], entry["dataset"])
        if key not in best:
            best[key] = entry
            continue
        searches = best[key]["searches"] + entry["searches"]
        if entry["cost"] < best[key]["cost"]:
            best[key] = {**entry, "searches": searches}
        else:
            log(f"kept the earlier {key}: {best[key]['cost']:.10g} <= {entry['cost']:.10g}")
            best[key] = {**best[key], "searches": searches}
    rank = {m: i for i, m in enumerate(models.available())}
    ordered = sorted(best.items(), key=lambda kv: (kv[0][1], rank[kv[0][0]]))
    return [entry for _, entry in ordered]


def paths(entry: dict) -> int:
    """The independent paths that reached ``entry``'s cost within
    :data:`~seatfit.fitting._search.BEST_RTOL`, summed over its searches (each search
    is a seed of its own, so its paths are independent of the others')."""
    top = entry["cost"] * (1 + BEST_RTOL)
    return sum(s["confirmations"] for s in entry["searches"] if s["cost"] <= top)


def table(pairs: list[dict]) -> str:
    """``pairs`` as a Markdown table, a row per dataset and a column per model: the
    cost (10 significant digits), then in brackets its :func:`paths` and the runs of
    the pair's heaviest search."""
    order = [m for m in models.available() if any(p["model"] == m for p in pairs)]
    cells = {
        (p["dataset"], p["model"]): (
            f"{p['cost']:.10g} ({paths(p)}; {max(s['runs'] for s in p['searches']):,})"
        )
        for p in pairs
    }
    rows = ["| dataset | " + " | ".join(order) + " |", "|---" * (len(order) + 1) + "|"]
    for name in dict.fromkeys(p["dataset"] for p in pairs):
        rows.append(f"| {name} | " + " | ".join(cells.get((name, m), "-") for m in order) + " |")
    return "\n".join(rows) + "\n"


def document(pairs: list[dict]) -> dict:
    """The file's JSON document for ``pairs``."""
    return {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "responses": list(RESPONSES),
        "updated_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "pairs": pairs,
    }


def _previous(parser: argparse.ArgumentParser, path: Path) -> list[dict]:
    if not path.exists():
        return []
    try:
        doc = json.loads(path.read_text())
        if doc.get("schema") != SCHEMA or doc.get("schema_version") != SCHEMA_VERSION:
            raise ValueError(f"schema {doc.get('schema')} {doc.get('schema_version')}")
        pairs = doc["pairs"]
        missing = [k for p in pairs for k in ENTRY_KEYS if k not in p]
        missing += [k for p in pairs for r in p["searches"] for k in SEARCH_KEYS if k not in r]
        missing += ["searches (empty)" for p in pairs if not p["searches"]]
        if missing:
            raise KeyError(missing[0])
        return pairs
    except (OSError, ValueError, KeyError, TypeError) as error:
        parser.error(
            f"--out: {path} exists but is not a reference optima file of schema "
            f"{SCHEMA} {SCHEMA_VERSION} ({type(error).__name__}: {error}); "
            "move it away or give another --out"
        )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m seatfit.benchmarks.reference", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--starts", type=int, default=256, help="runs per round")
    parser.add_argument("--budget", type=int, default=1024, help="runs per seed")
    parser.add_argument("--seeds", default="0,1", help="comma-separated seeds")
    parser.add_argument(
        "--models", default=",".join(models.available()), help="comma-separated models"
    )
    parser.add_argument(
        "--datasets", default=",".join(datasets.available()), help="comma-separated datasets"
    )
    parser.add_argument(
        "--method",
        choices=METHODS,
        default=PROTOCOL_METHOD,
        help=f"the search's local method (default {PROTOCOL_METHOD})",
    )
    parser.add_argument(
        "--confirmations",
        type=int,
        default=REQUIRED_CONFIRMATIONS,
        help="independent paths that end a seed's search early (default "
        f"{REQUIRED_CONFIRMATIONS}, the protocol's; more than --budget: run all of it)",
    )
    parser.add_argument("--out", type=Path, default=OUT, help=f"JSON file (default {OUT})")
    parser.add_argument(
        "--table", action="store_true", help="print --out as a Markdown table; fit nothing"
    )
    args = parser.parse_args(argv)
    if args.table:
        if not args.out.is_file():
            parser.error(f"--table: {args.out} is not a file; give the file with --out")
        print(table(_previous(parser, args.out)), end="")
        return 0
    seeds = parse_seeds(parser, "--seeds", args.seeds)
    models_ = parse_names(parser, "--models", args.models, models.available())
    names = parse_names(parser, "--datasets", args.datasets, datasets.available())
    if args.starts < 2 or args.budget < args.starts:
        parser.error(
            f"--starts {args.starts} --budget {args.budget}: give at least 2 starts per "
            "round and a budget of at least one round"
        )
    if args.confirmations < 1:
        parser.error(f"--confirmations {args.confirmations}: give at least 1")
    check_out(parser, args.out.parent)  # before hours of fitting, not after the first pair
    pairs = _previous(parser, args.out)
    # Written after every pair: a run cut short keeps what it found.
    search = reference(
        models_, names, args.starts, args.budget, seeds, args.method, args.confirmations
    )
    for entry in search:
        pairs = merged(pairs, [entry])
        write_text(args.out, json.dumps(json_ready(document(pairs)), indent=1) + "\n")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
