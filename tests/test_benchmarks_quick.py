"""The benchmark suite's quick mode runs end to end and writes a complete JSON report.

No timing is asserted (this machine is shared): only that every workload ran, every
figure is a finite positive number, and the baselines solve the same problem.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys

import pytest

WORKLOADS = {"response_jacobian", "warm_fit", "multistart", "step_profile", "cold_start", "cohort"}
METHODS = {
    "response_jacobian": {"seatfit", "numpy_fd"},
    "warm_fit": {"seatfit", "lmfit", "scipy"},
    "multistart": {"seatfit", "lmfit", "scipy"},
    "step_profile": {"trial step", "residual+jacobian", "decomposition"},
    "cold_start": {"seatfit rank"},
    "cohort": {"local, 1 worker", "local, 2 workers", "LocalCluster, 2 workers"},
}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench")
    done = subprocess.run(
        [sys.executable, "-m", "seatfit.benchmarks", "--quick", "--out", str(out)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    files = list(out.glob("quick-*.json"))
    assert len(files) == 1, files
    assert str(files[0]) in done.stdout  # the path is reported
    return json.loads(files[0].read_text()), done.stdout


def positive(value) -> bool:
    return isinstance(value, int | float) and math.isfinite(value) and value > 0


def test_header_describes_the_machine_and_settings(report):
    doc, _ = report
    assert doc["schema"] == "seatfit.benchmarks" and doc["schema_version"] == 2
    machine = doc["machine"]
    assert machine["cpu"] and machine["cores"] >= 1
    for package in ("seatfit", "jax", "numpy", "scipy", "lmfit"):
        assert machine["versions"][package]
    # A checkout's commit (this suite runs from one); None only outside git.
    commit = machine["seatfit_commit"]
    assert commit is None or re.fullmatch(r"[0-9a-f]{40}(\+modified)?", commit), commit
    assert doc["settings"]["mode"] == "quick"
    assert positive(doc["elapsed_s"])


def test_every_workload_and_method_has_finite_positive_figures(report):
    doc, stdout = report
    rows = doc["rows"]
    assert {r["workload"] for r in rows} == WORKLOADS
    for workload, methods in METHODS.items():
        assert {r["method"] for r in rows if r["workload"] == workload} == methods
    for r in rows:
        for key in ("median_s", "min_s", "max_s", "peak_rss_mib"):
            assert positive(r[key]), (r["workload"], r["method"], key, r[key])
        assert r["min_s"] <= r["median_s"] <= r["max_s"]
        assert r["repeats"] >= 1 and r["iqr_s"] >= 0
        if r["workload"] == "step_profile":
            assert r["lanes"] >= 1 and r["per_lane_s"] == pytest.approx(r["median_s"] / r["lanes"])
        if r["workload"] in ("warm_fit", "multistart"):
            assert positive(r["per_fit_s"]) and positive(r["best_cost"])
            assert 0 < r["fraction_at_best"] <= 1
            assert 1 <= r["fits"] <= r["starts"]
        assert r["workload"] in stdout and r["method"] in stdout  # the printed table
    assert {r["cache"] for r in rows if r["workload"] == "cold_start"} == {"empty", "warm"}
    cohort = doc["settings"]["cohort"]
    for r in rows:
        if r["workload"] == "cohort":
            assert positive(r["fits_per_s"]) and r["same_as_1_worker"] is True
            assert (r["model"], r["fits"]) == (cohort["model"], cohort["datasets"])


def test_ratios_and_slopes_are_finite(report):
    doc, _ = report
    for r in doc["rows"]:
        if r["method"] == "seatfit" and r["workload"] in ("warm_fit", "multistart"):
            assert positive(r["ratio_to_lmfit"]) and positive(r["ratio_to_scipy"])
    assert doc["slopes"], "no slope was computed"
    for s in doc["slopes"]:
        assert math.isfinite(s["slope"]) and len(s["points"]) >= 2
    assert {t["met"] for t in doc["targets"]} <= {True, False, None}
    assert any(t["measured"] is not None for t in doc["targets"])


def test_baselines_solve_the_same_problem(report):
    doc, _ = report
    for r in doc["rows"]:
        if r["workload"] == "response_jacobian" and r["method"] == "numpy_fd":
            # The numpy residual is the same arithmetic in another order: its weighted
            # residuals (up to ~300 here) agree to rounding, ~1e-13 absolute; 1e-9 would
            # still catch any modelling difference (those are >= 1e-6).
            assert r["residual_max_difference"] < 1e-9
            # A forward difference with step sqrt(eps) |u| is accurate to ~1e-7
            # relative for these smooth residuals; a wrong exact column would be O(1).
            assert r["jacobian_relative_difference"] < 1e-4
    for r in doc["rows"]:
        if r["method"] == "seatfit" and r["workload"] in ("warm_fit", "multistart"):
            # From the same starts the 2-DOF fit has one optimum (up to its mirror of
            # equal cost), which every solver reaches to its tolerances (ftol 1e-15):
            # seatfit ending 1e-6 above a baseline would mean it stopped early.
            assert r["best_same_starts_vs_lmfit"] <= 1e-6
            assert r["best_same_starts_vs_scipy"] <= 1e-6
