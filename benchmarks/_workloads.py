"""The workloads, each returning table rows (dicts) measured side by side.

1. ``response_jacobian``: residual and Jacobian of the benchmark problem at 100, 1,000
   and 10,000 frequencies, one parameter set: seatfit's compiled ``jax.jacfwd`` of its
   residual against the numpy response with a forward-difference Jacobian (the
   ``n + 1`` evaluations a finite-difference fit pays per iteration).
2. ``warm_fit``: one fit from the default start, compiled code already warm.
3. ``multistart``: fits from 64 and 1,024 starts. seatfit solves every start; the
   baselines solve the first ``baseline_starts`` of the same design (the default
   start first), so their best cost is compared with seatfit's over the same starts
   as well as over all of them.
4. ``step_profile`` (``_step_profile.py``): one trial step of the engine's lanes and
   its two largest parts.
5. ``cold_start``: ``seatfit rank`` of several models on the demo curve as a fresh
   process, once with an empty persistent compilation cache and once with it warm.
6. ``cohort`` (``_cohort_bench.py``): ``seatfit cohort`` of a synthetic cohort (4 DOF;
   2 DOF in quick mode) with 1 and 2 local workers and on a 2-worker Dask LocalCluster;
   fits per second.

Every seatfit fit goes through the public ``seatfit.fitting.minimize`` with the
default :class:`~seatfit.fitting.LMOptions`; the baselines get the same tolerances.
"""

from __future__ import annotations

import os
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

import jax
import numpy as np

from seatfit import fitting
from seatfit._environment import default_workers
from seatfit.benchmarks import BLAS_THREADS_SET
from seatfit.benchmarks._baselines import NumpyResidual, fd_jacobian, fit_lmfit, fit_scipy
from seatfit.benchmarks._measure import measure, run_process
from seatfit.benchmarks._problems import bench_problem
from seatfit.fitting._levenberg_marquardt import compiled_lm

#: Starts within this relative distance of the best cost "reach the best".
BEST_RTOL = 1e-9

BASELINES = {"lmfit": fit_lmfit, "scipy": fit_scipy}


@dataclass(frozen=True)
class Settings:
    """What one benchmark run measures (``quick()`` and ``full()`` are the two presets)."""

    mode: str
    models: tuple[str, ...]
    frequencies: tuple[int, ...]
    starts: tuple[int, ...]
    fit_points: int
    baseline_starts: dict[str, int]  # per model: starts the baselines solve
    repeats_evaluation: int
    repeats_fit: int
    repeats_large: int  # seatfit fits with more than 64 starts
    cold_models: tuple[str, ...]
    cold_starts: int
    cold_holdout_bands: int
    tolerances: dict = field(default_factory=dict)
    cohort_datasets: int = 200  # the cohort workload (_cohort_bench.py): subjects
    cohort_starts: int = 16
    cohort_model: str = "4dof"  # the model the cohort's subjects come from and are fitted by

    @classmethod
    def full(cls) -> Settings:
        return cls(
            mode="full",
            models=("2dof", "4dof", "7dof", "11dof"),
            frequencies=(100, 1000, 10000),
            starts=(64, 1024),
            fit_points=200,
            baseline_starts={"2dof": 16, "4dof": 16, "7dof": 8, "11dof": 4},
            repeats_evaluation=20,
            repeats_fit=3,
            repeats_large=1,
            cold_models=("2dof", "4dof", "7dof", "11dof"),
            cold_starts=64,
            cold_holdout_bands=5,
            tolerances=default_tolerances(),
        )

    @classmethod
    def quick(cls) -> Settings:
        """Every workload on the smallest cases: proves the suite works (< 2 minutes)."""
        return cls(
            mode="quick",
            models=("2dof",),
            frequencies=(100, 1000),
            starts=(8,),
            fit_points=100,
            baseline_starts={"2dof": 2},
            repeats_evaluation=5,
            repeats_fit=2,
            repeats_large=1,
            cold_models=("2dof",),
            cold_starts=4,
            cold_holdout_bands=2,
            tolerances=default_tolerances(),
            cohort_datasets=2,
            cohort_starts=1,
            cohort_model="2dof",
        )

    def describe(self) -> dict:
        return {
            "mode": self.mode,
            "models": list(self.models),
            "frequencies": list(self.frequencies),
            "starts": list(self.starts),
            "fit_points": self.fit_points,
            "baseline_starts": dict(self.baseline_starts),
            "repeats": {
                "evaluation": self.repeats_evaluation,
                "fit": self.repeats_fit,
                "large_fit": self.repeats_large,
            },
            "cold_start": {
                "models": list(self.cold_models),
                "starts": self.cold_starts,
                "holdout_bands": self.cold_holdout_bands,
            },
            "tolerances": dict(self.tolerances),
            "best_rtol": BEST_RTOL,
            "cohort": {
                "model": self.cohort_model,
                "datasets": self.cohort_datasets,
                "starts": self.cohort_starts,
            },
        }


def default_tolerances() -> dict:
    """seatfit's default stopping rules, which the baselines get too."""
    options = fitting.LMOptions()
    return {
        "max_iterations": options.max_iterations,
        "ftol": options.ftol,
        "xtol": options.xtol,
        "gtol": options.gtol,
    }


def _row(workload: str, model: str, method: str, timing, **figures) -> dict:
    return {"workload": workload, "model": model, "method": method, **timing.summary(), **figures}


# -- 1. response + Jacobian ---------------------------------------------------------


def _seatfit_residual_and_jacobian(problem):
    """Compiled ``u -> (r, J)`` of seatfit's residual, as the LM engine evaluates it."""
    parameters = problem.parameters
    residual = problem.problem.residual_function

    def r_of_u(u, args):
        return residual(parameters.to_physical(u), *args)

    def both(u, args):
        return r_of_u(u, args), jax.jacfwd(r_of_u)(u, args)

    return jax.jit(both)


def response_jacobian(settings: Settings, model: str) -> list[dict]:
    rows = []
    for points in settings.frequencies:
        problem = bench_problem(model, points)
        u = problem.start
        args = problem.problem.residual_args
        both = _seatfit_residual_and_jacobian(problem)
        timing, (r, jac) = measure(
            lambda both=both, u=u, args=args: jax.block_until_ready(both(u, args)),
            repeats=settings.repeats_evaluation,
        )
        rows.append(
            _row(
                "response_jacobian",
                model,
                "seatfit",
                timing,
                frequencies=points,
                free_parameters=int(u.size),
            )
        )
        residual = NumpyResidual(problem)
        timing_np, (r_np, jac_np) = measure(
            lambda residual=residual, u=u: fd_jacobian(residual, u),
            repeats=settings.repeats_evaluation,
        )
        # The two residuals are the same function (to rounding); the forward-difference
        # Jacobian is accurate to ~sqrt(eps) relative, which this records.
        rows.append(
            _row(
                "response_jacobian",
                model,
                "numpy_fd",
                timing_np,
                frequencies=points,
                free_parameters=int(u.size),
                residual_max_difference=float(np.max(np.abs(np.asarray(r) - r_np))),
                jacobian_relative_difference=float(
                    np.max(np.abs(np.asarray(jac) - jac_np)) / np.max(np.abs(jac_np))
                ),
            )
        )
    return rows


# -- 2 and 3. fits ------------------------------------------------------------------


def _seatfit_fit(problem, starts: np.ndarray):
    """``fitting.minimize`` of the benchmark problem from internal ``starts`` (S, n)."""
    parameters = problem.parameters
    solution = fitting.minimize(
        problem.problem.residual_function,
        parameters,
        starts=parameters.free_physical(starts),
        args=problem.problem.residual_args,
        options=fitting.LMOptions(),
    )
    return solution.runs


def _compile(problem, design: np.ndarray) -> None:
    """Compile everything a seatfit fit from ``design`` runs, without running it all.

    The LM engine for this number of starts is compiled ahead of time (``jax.jit``
    keeps it for the call); a one-start fit compiles the rest (the residual and
    Jacobian at the optimum). So a timed fit of many starts is not run twice.
    """
    parameters = problem.parameters
    lo, hi = parameters.internal_bounds()
    engine = compiled_lm(problem.problem.residual_function, parameters.layout, fitting.LMOptions())
    engine.lower(
        np.clip(design, lo, hi), parameters.base_values(), lo, hi, problem.problem.residual_args
    ).compile()
    _seatfit_fit(problem, design[:1])


def _fit_figures(costs: np.ndarray, iterations: np.ndarray, fits: int) -> dict:
    finite = np.where(np.isfinite(costs), costs, np.inf)
    best = float(np.min(finite))
    return {
        "fits": fits,
        "best_cost": best,
        "fraction_at_best": float(np.mean(finite <= best * (1.0 + BEST_RTOL))),
        "iterations_mean": float(np.mean(iterations)),
        "iterations_max": int(np.max(iterations)),
    }


def fits(settings: Settings, model: str, workload: str, count: int, repeats: int) -> list[dict]:
    """seatfit from ``count`` starts and both baselines from the first few of them."""
    problem = bench_problem(model, settings.fit_points)
    design = problem.starts(count)
    _compile(problem, design)
    timing, runs = measure(lambda: _seatfit_fit(problem, design), repeats=repeats, warmup=0)
    subset = min(settings.baseline_starts.get(model, 1), count)
    seatfit_row = _row(
        workload,
        model,
        "seatfit",
        timing,
        starts=count,
        per_fit_s=timing.median_s / count,
        # Trial steps of all starts: the lanes make them together, so this is the cost
        # of one step of one start, refills and the lanes' idle tail included.
        per_iteration_s=timing.median_s / int(np.sum(runs.iterations)),
        **_fit_figures(runs.cost, runs.iterations, count),
        best_cost_first_starts=float(np.min(runs.cost[:subset])),
    )
    rows = [seatfit_row]
    for name, run_baseline in BASELINES.items():
        timing_b, results = _baseline(name, run_baseline, problem, design[:subset], settings)
        costs = np.array([r.cost for r in results])
        evaluations = np.array([r.nfev for r in results])
        row = _row(
            workload,
            model,
            name,
            timing_b,
            starts=count,
            per_fit_s=timing_b.median_s / subset,
            **_fit_figures(costs, evaluations, subset),
            evaluations_mean=float(np.mean(evaluations)),
        )
        row.pop("iterations_mean")
        row.pop("iterations_max")
        rows.append(row)
        seatfit_row[f"ratio_to_{name}"] = row["per_fit_s"] / seatfit_row["per_fit_s"]
        # Equal or lower within BEST_RTOL, over all starts and over the same starts.
        seatfit_row[f"best_vs_{name}"] = (seatfit_row["best_cost"] - row["best_cost"]) / row[
            "best_cost"
        ]
        seatfit_row[f"best_same_starts_vs_{name}"] = (
            seatfit_row["best_cost_first_starts"] - row["best_cost"]
        ) / row["best_cost"]
    return rows


#: Baseline runs already measured, by (method, problem, starts): the 1,024-start design
#: begins with the 64-start one, so its baseline subset is the same and is not rerun.
_BASELINE_RUNS: dict = {}


def _baseline(name, run_baseline, problem, starts: np.ndarray, settings: Settings):
    key = (name, id(problem), starts.tobytes())
    if key not in _BASELINE_RUNS:
        results = []

        def solve_all():
            results[:] = [run_baseline(problem, u0, settings.tolerances) for u0 in starts]

        timing, _ = measure(solve_all, repeats=1, warmup=0)
        _BASELINE_RUNS[key] = (timing, list(results))
    return _BASELINE_RUNS[key]


def warm_fit(settings: Settings, model: str) -> list[dict]:
    return fits(settings, model, "warm_fit", 1, settings.repeats_fit)


def multistart(settings: Settings, model: str) -> list[dict]:
    rows = []
    for count in settings.starts:
        repeats = settings.repeats_fit if count <= 64 else settings.repeats_large
        rows += fits(settings, model, "multistart", count, repeats)
    return rows


# -- 4. cold start ------------------------------------------------------------------


def cold_start(settings: Settings) -> list[dict]:
    """``seatfit rank demo`` as a fresh process: empty, then warm compilation cache."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="seatfit-bench-") as tmp:
        cache = Path(tmp) / "cache"
        env = dict(os.environ, SEATFIT_CACHE_DIR=str(cache))
        if BLAS_THREADS_SET:  # set by this suite for the baselines: not what users run
            env.pop("OPENBLAS_NUM_THREADS", None)
        argv = [
            sys.executable,
            "-m",
            "seatfit.cli",
            "rank",
            "demo",
            "--models",
            ",".join(settings.cold_models),
            "--starts",
            str(settings.cold_starts),
            "--holdout-bands",
            str(settings.cold_holdout_bands),
        ]
        default = default_workers()  # seatfit rank's --workers
        # The default workers with an empty, then a warm cache; then one process, where
        # that differs (one model is always fitted in the main process).
        runs = [("empty", default), ("warm", default)]
        if default > 1 and len(settings.cold_models) > 1:
            runs.append(("warm", 1))
        for label, workers in runs:
            out = Path(tmp) / f"{label}_{workers}"
            run = run_process(
                [*argv, "--workers", str(workers), "--out", str(out)], env=env, cwd=tmp
            )
            if run.returncode != 0:
                raise RuntimeError(f"seatfit rank exited with {run.returncode}:\n{run.stderr_tail}")
            entries = sum(1 for p in cache.rglob("*") if p.is_file())
            rows.append(
                {
                    "workload": "cold_start",
                    "model": "+".join(settings.cold_models),
                    "method": "seatfit rank",
                    "cache": label,
                    "workers": workers,
                    "default_workers": workers == default,
                    "median_s": run.wall_s,
                    "min_s": run.wall_s,
                    "max_s": run.wall_s,
                    "iqr_s": 0.0,
                    "repeats": 1,
                    "peak_rss_mib": run.peak_rss_mib,
                    "rss_scope": "process tree",
                    "starts": settings.cold_starts,
                    "cache_files": entries,
                }
            )
    return rows
