"""One fit on one or more processes: ``seatfit fit --workers N`` side by side, interleaved.

``python -m seatfit.benchmarks.fit_workers [--models 7dof,11dof] [--datasets demo]
[--workers 1,2] [--repeats 3]`` runs the command line's default fit of every model on
every dataset, ``repeats`` times for each worker count, in turn (1, 2, 1, 2, ...), each
a fresh ``python -m seatfit.cli fit`` process with the persistent compilation cache
(warmed by one untimed run per worker count first): what a user waits for, helper
start-up included. Every run's ``fit.json`` must equal the first's (the helpers change
no result, ``fitting/_helpers.py``). The JSON
(``benchmarks/results/fit_workers-<UTC time>.json``, schema ``seatfit.fit_workers``
version 1) holds the machine, every run's seconds, and per pair and worker count the
median and its ratio to one worker's median; a table is printed.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from seatfit import datasets, models
from seatfit.benchmarks import _report
from seatfit.benchmarks._main import check_out
from seatfit.benchmarks._options import parse_names, parse_seeds
from seatfit.benchmarks.hit_rate import write

RESULTS = Path(__file__).resolve().parent / "results"
SCHEMA = "seatfit.fit_workers"


def _fit_seconds(model: str, name: str, workers: int, out: Path) -> float:
    """Wall seconds of ``seatfit fit name model --workers workers --out out``."""
    command = [sys.executable, "-m", "seatfit.cli", "fit", name, model]
    command += ["--workers", str(workers), "--out", str(out)]
    started = time.perf_counter()
    done = subprocess.run(command, capture_output=True, text=True)
    seconds = time.perf_counter() - started
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed: {done.stderr.strip()}")
    return seconds


def pair(model: str, name: str, workers: list[int], repeats: int, log=print) -> dict:
    """Interleaved runs of one (model, dataset) pair: seconds per worker count, their
    medians and ratios to the first count's, and whether every fit.json was the same."""
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        outs = []
        for w in workers:  # untimed: the compilation cache of each shape
            _fit_seconds(model, name, w, root / f"warm{w}")
            outs.append(root / f"warm{w}")
        seconds: dict[int, list[float]] = {w: [] for w in workers}
        for r in range(repeats):
            for w in workers:
                out = root / f"run{r}-{w}"
                seconds[w].append(_fit_seconds(model, name, w, out))
                outs.append(out)
                log(f"{model} {name} --workers {w}: {seconds[w][-1]:.1f} s")
        first = (outs[0] / "fit.json").read_bytes()
        same = all((o / "fit.json").read_bytes() == first for o in outs)
    medians = {w: statistics.median(s) for w, s in seconds.items()}
    return {
        "model": model,
        "dataset": name,
        "same_results": same,
        "seconds": {str(w): s for w, s in seconds.items()},
        "median_seconds": {str(w): m for w, m in medians.items()},
        "ratio_to_first": {str(w): m / medians[workers[0]] for w, m in medians.items()},
    }


def table(pairs: list[dict]) -> str:
    lines = ["| model | dataset | workers | median s | ratio | runs (s) | same fit.json |"]
    lines.append("|---|---|---|---|---|---|---|")
    for p in pairs:
        for w, m in p["median_seconds"].items():
            runs = ", ".join(f"{s:.1f}" for s in p["seconds"][w])
            lines.append(
                f"| {p['model']} | {p['dataset']} | {w} | {m:.1f} | "
                f"{p['ratio_to_first'][w]:.2f} | {runs} | {'yes' if p['same_results'] else 'NO'} |"
            )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m seatfit.benchmarks.fit_workers", description=__doc__.splitlines()[0]
    )
    parser.add_argument("--models", default="7dof,11dof")
    parser.add_argument("--datasets", default="demo")
    parser.add_argument("--workers", default="1,2", help="worker counts, the first the baseline")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--out", type=Path, default=RESULTS)
    args = parser.parse_args(argv)
    models_ = parse_names(parser, "--models", args.models, models.available())
    names = parse_names(parser, "--datasets", args.datasets, datasets.available())
    workers = parse_seeds(parser, "--workers", args.workers)
    if not workers or min(workers) < 1 or args.repeats < 1:
        parser.error("--workers takes counts of at least 1 and --repeats at least 1")
    check_out(parser, args.out)
    doc = {
        "schema": SCHEMA,
        "schema_version": 1,
        "created_utc": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "machine": _report.machine(),
        "repeats": args.repeats,
        "pairs": [pair(m, n, workers, args.repeats) for m in models_ for n in names],
    }
    print(table(doc["pairs"]))
    print(f"wrote {write(doc, args.out, 'fit_workers')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
