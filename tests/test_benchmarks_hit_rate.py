"""The hit-rate benchmark: targets, reached runs and false confirmations, and its CLI."""

from __future__ import annotations

import json

import pytest
from usage_errors import usage_error

from seatfit.benchmarks import hit_rate
from seatfit.benchmarks.hit_rate import hit_rates, main, pair_summary
from seatfit.fitting._fit import default_budget
from seatfit.fitting._search import BEST_RTOL

PAIR = ("2dof", "synthetic_2dof")


@pytest.fixture(scope="module")
def own_target():
    """Two seeds of the default 2dof fit, the target being their best cost."""
    return hit_rates([PAIR[0]], [PAIR[1]], [0, 1], log=lambda line: None)


def test_the_best_run_is_the_target_without_a_reference(own_target):
    (pair,) = own_target["pairs"]
    costs = [r["cost"] for r in own_target["runs"]]
    assert pair["target"] == min(costs) and pair["target_from"] == "these runs"
    assert pair["reached"] == sum(c <= min(costs) * (1 + BEST_RTOL) for c in costs)
    assert pair["hit_rate"] == pair["reached"] / 2
    # A run is falsely confirmed only when it is confirmed and short of the target.
    assert pair["falsely_confirmed"] == sum(
        r["confirmed"] and not r["reached"] for r in own_target["runs"]
    )
    assert all(r["confirmed"] == (r["confirmations"] >= 3) for r in own_target["runs"])
    assert own_target["budget"] == default_budget(64)


def test_a_lower_reference_is_reached_by_no_run_and_unmasks_confirmations(own_target):
    runs = [dict(r) for r in own_target["runs"]]
    lower = min(r["cost"] for r in runs) * (1 - 10 * BEST_RTOL)
    pair = pair_summary(runs, lower)
    assert pair["target"] == lower and pair["target_from"] == "reference"
    assert pair["reached"] == 0 and not any(r["reached"] for r in runs)
    assert pair["falsely_confirmed"] == sum(r["confirmed"] for r in runs)
    # A higher reference is not a target: the runs' own best is.
    assert pair_summary(runs, 2 * lower)["target_from"] == "these runs"


def test_the_command_writes_its_json(tmp_path, capsys, monkeypatch):
    budgets, real_fit = [], hit_rate.fit

    def fit(*args, **kwargs):
        budgets.append(kwargs["budget"])
        return real_fit(*args, **kwargs)

    monkeypatch.setattr(hit_rate, "fit", fit)
    argv = ["--models", "2dof", "--datasets", PAIR[1], "--seeds", "3", "--budget", "64"]
    assert main([*argv, "--out", str(tmp_path)]) == 0
    (path,) = tmp_path.glob("hit_rate-*.json")
    doc = json.loads(path.read_text())
    assert doc["schema"] == "seatfit.hit_rate" and [r["seed"] for r in doc["runs"]] == [3]
    # The fit got the budget, and the file says which it was.
    assert budgets == [64] and doc["budget"] == 64
    assert "reached 1 of 1" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--models", "3dof"], ["--models", "unknown 3dof", "11dof"]),
        (["--datasets", "nope"], ["--datasets", "unknown nope", "demo"]),
        (["--seeds", "a"], ["--seeds", "integers"]),
        (["--budget", "10"], ["--budget 10", "at least 64"]),
        (["--budget", "x"], ["--budget", "invalid int value"]),
        (["--reference", "{tmp}/none.json"], ["--reference", "none.json", "FileNotFoundError"]),
        (["--reference", "{tmp}/bad.json"], ["--reference", "bad.json", "KeyError", "pairs"]),
        (["--models", "2dof", "--out", "{tmp}/bad.json"], ["--out", "writable folder"]),
    ],
)
def test_bad_arguments_are_one_line_and_exit_2(argv, words, tmp_path, capsys):
    (tmp_path / "bad.json").write_text("{}\n")  # JSON, but not a reference optima file
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "out")]
    last = usage_error(main, argv, capsys)
    assert all(w in last for w in words)
    # Nothing measured or written, and the given file untouched.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json"]
    assert (tmp_path / "bad.json").read_text() == "{}\n"
