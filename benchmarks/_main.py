"""The benchmark command: run the workloads of a :class:`Settings`, report, write JSON."""

from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

from seatfit.benchmarks import _report, _workloads
from seatfit.benchmarks._cohort_bench import cohort
from seatfit.benchmarks._step_profile import step_profile
from seatfit.benchmarks._workloads import Settings

RESULTS = Path(__file__).resolve().parent / "results"


#: Per-model workloads, in the order they run; then the cold start of all models and
#: the cohort (``_cohort_bench.py``).
PER_MODEL = {
    "response_jacobian": _workloads.response_jacobian,
    "warm_fit": _workloads.warm_fit,
    "multistart": _workloads.multistart,
    "step_profile": step_profile,
}
WORKLOADS = (*PER_MODEL, "cold_start", "cohort")


def run(settings: Settings, out: Path = RESULTS, log=print, only=WORKLOADS) -> Path:
    """Measure the workloads ``only`` of ``settings``; returns the JSON path written."""
    started = time.perf_counter()
    machine = _report.machine()
    rows = []
    for name in (w for w in WORKLOADS if w in only):
        if name == "cohort":
            log(f"[{time.perf_counter() - started:7.1f} s] cohort {settings.cohort_model}")
            rows += cohort(settings)
            continue
        for model in settings.models if name != "cold_start" else ("+".join(settings.cold_models),):
            log(f"[{time.perf_counter() - started:7.1f} s] {name} {model}")
            if name == "cold_start":
                rows += _workloads.cold_start(settings)
            else:
                rows += PER_MODEL[name](settings, model)
    doc = _report.document(settings.describe(), machine, rows, time.perf_counter() - started)
    path = _report.write(doc, out)
    log(_report.table(doc))
    log(f"wrote {path}")
    return path


def check_out(parser: argparse.ArgumentParser, out: Path) -> None:
    """Make the ``--out`` folder or stop with one line (exit 2): checked before
    measuring, so that a bad folder fails now and not after the run."""
    try:
        out.mkdir(parents=True, exist_ok=True)
        if not os.access(out, os.W_OK):
            raise PermissionError("not writable")
    except OSError as error:
        parser.error(f"--out: cannot write the JSON to {out} ({error}); give a writable folder")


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
    parser.add_argument(
        "--only",
        default=",".join(WORKLOADS),
        help=f"comma-separated workloads to run (default all: {','.join(WORKLOADS)})",
    )
    args = parser.parse_args(argv)
    only = tuple(w.strip() for w in args.only.split(",") if w.strip())
    unknown = sorted(set(only) - set(WORKLOADS))
    if unknown or not only:
        parser.error(
            f"--only: unknown workload {', '.join(unknown) or '(none)'}; use {','.join(WORKLOADS)}"
        )
    check_out(parser, args.out)
    settings = Settings.quick() if args.quick else Settings.full()
    run(settings, args.out, log=lambda text: print(text, flush=True, file=sys.stdout), only=only)
    return 0
