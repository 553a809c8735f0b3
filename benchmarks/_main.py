"""The benchmark command: run the workloads of a :class:`Settings`, report, write JSON."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from seatfit.benchmarks import _report, _workloads
from seatfit.benchmarks._workloads import Settings

RESULTS = Path(__file__).resolve().parent / "results"


def run(settings: Settings, out: Path = RESULTS, log=print) -> Path:
    """Measure everything ``settings`` asks for; returns the JSON path written."""
    started = time.perf_counter()
    machine = _report.machine()
    rows = []
    steps = [("response_jacobian", _workloads.response_jacobian)]
    steps += [("warm_fit", _workloads.warm_fit), ("multistart", _workloads.multistart)]
    for name, workload in steps:
        for model in settings.models:
            log(f"[{time.perf_counter() - started:7.1f} s] {name} {model}")
            rows += workload(settings, model)
    log(f"[{time.perf_counter() - started:7.1f} s] cold_start")
    rows += _workloads.cold_start(settings)
    doc = _report.document(settings.describe(), machine, rows, time.perf_counter() - started)
    path = _report.write(doc, out)
    log(_report.table(doc))
    log(f"wrote {path}")
    return path


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m seatfit.benchmarks", description=__doc__.splitlines()[0]
    )
    parser.add_argument(
        "--quick", action="store_true", help="smallest cases only: proves the suite works"
    )
    parser.add_argument(
        "--out", type=Path, default=RESULTS, help=f"folder for the JSON (default {RESULTS})"
    )
    args = parser.parse_args(argv)
    settings = Settings.quick() if args.quick else Settings.full()
    run(settings, args.out, log=lambda text: print(text, flush=True, file=sys.stdout))
    return 0
