"""The time-to-target benchmark: runs needed for 95 %, the three methods side by side."""

from __future__ import annotations

import json
import math

import pytest
from usage_errors import usage_error

from seatfit.benchmarks.time_to_target import METHODS, main, method_summary, runs_for
from seatfit.fitting._search import BEST_RTOL


@pytest.mark.parametrize("reached, runs", [(1, 2), (1, 10), (3, 64), (9, 10), (63, 64)])
def test_runs_for_95_is_the_fewest_runs_that_reach_it_with_95_percent(reached, runs):
    p = reached / runs
    n = runs_for(reached, runs)
    assert 1.0 - (1.0 - p) ** n >= 0.95
    assert 1.0 - (1.0 - p) ** (n - 1) < 0.95


def test_runs_for_95_is_one_when_every_run_reached_it_and_none_when_none_did():
    assert runs_for(5, 5) == 1
    assert runs_for(0, 5) is None


def test_a_target_never_reached_gives_a_lower_bound_of_every_run_made():
    runs = [{"cost": 2.0}, {"cost": 3.0}]
    summary = method_summary(runs, target=1.0, seconds_per_run=1.5)
    assert summary["reached"] == 0 and summary["runs_for_95"] is None
    assert summary["seconds_to_95"] == 2 * 1.5 and summary["estimate"].startswith("lower")
    half = method_summary(runs, target=2.0, seconds_per_run=1.5)
    assert [r["reached"] for r in runs] == [True, False]
    assert half["runs_for_95"] == math.ceil(math.log(0.05) / math.log(0.5)) == 5
    assert half["seconds_to_95"] == 5 * 1.5


def test_the_command_runs_the_three_methods_on_one_cost(tmp_path, capsys):
    argv = ["--models", "2dof", "--datasets", "synthetic_2dof", "--seeds", "0"]
    argv += ["--starts", "3", "--de-seeds", "0", "--out", str(tmp_path)]
    assert main(argv) == 0
    (path,) = tmp_path.glob("time_to_target-*.json")
    doc = json.loads(path.read_text())
    assert doc["schema"] == "seatfit.time_to_target" and doc["settings"]["lmfit_starts"] == 3
    (pair,) = doc["pairs"]
    by_method = {m: [r for r in pair["runs"] if r["method"] == m] for m in METHODS}
    assert [len(by_method[m]) for m in METHODS] == [1, 3, 1]
    for method, runs in by_method.items():
        summary = pair["methods"][method]
        assert summary["reached"] == sum(
            r["cost"] <= pair["target"] * (1 + BEST_RTOL) for r in runs
        )
    # The synthetic 2 DOF curve has one optimum, which every method finds: the numpy
    # residual of the baselines is seatfit's cost (same data, weights and box), so the
    # bests agree to the stopping tolerances (1e-10 relative), far inside BEST_RTOL.
    bests = [pair["methods"][m]["best"] for m in METHODS]
    assert max(bests) <= min(bests) * (1 + BEST_RTOL)
    out = capsys.readouterr().out
    assert "| synthetic_2dof | 2dof |" in out and f"wrote {path}" in out


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--de-seeds", "x"], ["--de-seeds", "integers"]),
        (["--starts", "0"], ["--starts", "at least 1"]),
        (["--models", "3dof"], ["--models", "unknown 3dof"]),
    ],
)
def test_bad_arguments_are_one_line_and_exit_2(argv, words, tmp_path, capsys):
    last = usage_error(main, [*argv, "--out", str(tmp_path / "out")], capsys)
    assert all(w in last for w in words)
    assert not (tmp_path / "out").exists()
