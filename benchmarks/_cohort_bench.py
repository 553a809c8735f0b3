"""The ``cohort`` workload: ``seatfit cohort`` of a synthetic cohort, fits per second.

``settings.cohort_datasets`` subjects of the model ``settings.cohort_model`` (4 DOF; 2
DOF in quick mode, which only proves that the workload runs; each stiffness and damper
the default set's value times ``exp(0.1 z)``, seeded; seat-to-head transmissibility, 100
points, 2 % noise), fitted by ``seatfit cohort --models MODEL --starts
settings.cohort_starts`` as a fresh process, three ways:

- ``local, 1 worker`` (``--workers 1``, in the process) and ``local, 2 workers``;
- ``LocalCluster, 2 workers``: ``--scheduler`` of a ``dask.distributed.LocalCluster``
  started here beforehand (2 worker processes, 1 thread each, 127.0.0.1); its start-up
  is not timed, and the peak memory is that of the client process tree only.

Each run has an empty output folder and the same persistent compilation cache, filled
first by a warm-up run on two of the datasets (not in quick mode), so the figures are
the fitting rate,
not compile time (each worker process still loads the compiled code: seconds). The
rows say whether each run's ``cohort.csv`` equals the one-worker run's.
"""

from __future__ import annotations

import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

from seatfit import datasets, models
from seatfit.benchmarks._measure import run_process

SPREAD = 0.1
POINTS = 100
NOISE = 0.02
SEED = 200


def write_cohort(folder: Path, count: int, model_name: str) -> list[str]:
    """``count`` synthetic subjects of the model ``model_name`` as files in ``folder``."""
    model = models.load(model_name)
    center = model.default_parameters()
    rng = np.random.default_rng(SEED)
    frequency_hz = np.linspace(0.5, 20.0, POINTS)
    paths = []
    for i in range(count):
        z = rng.standard_normal(len(center))
        values = {
            n: v * math.exp(SPREAD * zi) if n[0] in "kc" else v
            for (n, v), zi in zip(center.items(), z, strict=True)
        }
        d = datasets.synthesize(
            model, values, frequency_hz, responses=("stht",), noise=NOISE, seed=SEED + i,
            name=f"subject_{i + 1:03d}",
        )  # fmt: skip
        paths.append(str(datasets.write(d, folder / f"subject_{i + 1:03d}.csv")))
    return paths


def cohort(settings) -> list[dict]:
    """Rows of the ``cohort`` workload (see the module docstring)."""
    from distributed import LocalCluster

    rows = []
    with tempfile.TemporaryDirectory(prefix="seatfit-bench-cohort-") as tmp:
        tmp = Path(tmp)
        data = tmp / "data"
        data.mkdir()
        paths = write_cohort(data, settings.cohort_datasets, settings.cohort_model)
        env = dict(os.environ, SEATFIT_CACHE_DIR=str(tmp / "cache"))
        env.pop("SEATFIT_SCHEDULER", None)
        base = [sys.executable, "-m", "seatfit.cli", "cohort", "--models", settings.cohort_model,
                "--starts", str(settings.cohort_starts)]  # fmt: skip

        def run(label, extra, inputs):
            out = tmp / label
            done = run_process([*base, *inputs, *extra, "--out", str(out)], env=env, cwd=tmp)
            if done.returncode != 0:
                raise RuntimeError(f"seatfit cohort exited {done.returncode}:\n{done.stderr_tail}")
            return done, out

        if settings.mode != "quick":  # quick mode proves the workload runs, no more
            run("warmup", ["--workers", "1"], paths[:2])
        with LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            host="127.0.0.1",
            dashboard_address=None,
        ) as cluster:
            configs = [
                ("local, 1 worker", "local1", ["--workers", "1"], 1, "process tree"),
                ("local, 2 workers", "local2", ["--workers", "2"], 2, "process tree"),
                ("LocalCluster, 2 workers", "cluster", ["--scheduler", cluster.scheduler_address],
                 2, "client process tree"),
            ]  # fmt: skip
            reference = None
            for method, label, extra, workers, scope in configs:
                done, out = run(label, extra, paths)
                table = (out / "cohort.csv").read_bytes()
                reference = reference or table
                fits = settings.cohort_datasets
                rows.append(
                    {
                        "workload": "cohort",
                        "model": settings.cohort_model,
                        "method": method,
                        "datasets": fits,
                        "workers": workers,
                        "starts": settings.cohort_starts,
                        "fits": fits,
                        "median_s": done.wall_s,
                        "min_s": done.wall_s,
                        "max_s": done.wall_s,
                        "iqr_s": 0.0,
                        "repeats": 1,
                        "per_fit_s": done.wall_s / fits,
                        "fits_per_s": fits / done.wall_s,
                        "peak_rss_mib": done.peak_rss_mib,
                        "rss_scope": scope,
                        "same_as_1_worker": table == reference,
                    }
                )
    return rows
