"""``seatfit rank`` on several datasets and on a folder, and its answers to bad input."""

from __future__ import annotations

import csv
import json
import subprocess
import sys

import pytest

from seatfit import datasets
from seatfit.cli import main

#: Two small models and two starts: these tests check the files, not the fits.
QUICK = ("--models", "2dof,4dof", "--starts", "2", "--holdout-bands", "2")


@pytest.fixture(scope="module")
def data_folder(tmp_path_factory):
    """A folder holding two bundled datasets as seatfit CSV files (+ their sidecars)."""
    folder = tmp_path_factory.mktemp("data")
    for name in ("synthetic_2dof", "synthetic_4dof"):
        datasets.write(datasets.load(name).band(0.5, 12.0), folder / f"{name}.csv")
    return folder


@pytest.fixture(scope="module")
def several(data_folder, tmp_path_factory):
    out = tmp_path_factory.mktemp("several")
    assert main(["rank", str(data_folder), "demo", *QUICK, "--out", str(out)]) == 0
    return out


def test_several_datasets_get_one_ranking_each_and_a_summary(several):
    labels = ("demo", "synthetic_2dof", "synthetic_4dof")
    for label in labels:
        ranking = json.loads((several / label / "ranking.json").read_text())
        assert ranking["dataset"]["name"] == label
        assert [r["model"] for r in sorted(ranking["rows"], key=lambda r: r["rank"])] == [
            r["model"] for r in ranking["rows"]
        ]
        for model in ("2dof", "4dof"):
            assert (several / label / model / "fit.json").is_file()
        assert (several / label / "report.html").is_file()
    with open(several / "summary.csv", newline="") as f:
        table = list(csv.reader(f))
    assert table[0] == ["model", *labels]
    for row in table[1:]:
        model = row[0]
        for label, cell in zip(labels, row[1:], strict=True):
            saved = json.loads((several / label / "ranking.json").read_text())
            assert int(cell) == next(r["rank"] for r in saved["rows"] if r["model"] == model)
    assert sorted(r[0] for r in table[1:]) == ["2dof", "4dof"]
    lines = (several / "summary.md").read_text().splitlines()
    assert sum(ln.startswith("|") for ln in lines) == 2 + 2  # header, rule, two models


def test_report_rewrites_every_ranking_and_the_same_summary(several):
    before = {p: p.read_bytes() for p in several.rglob("*.md")} | {
        p: p.read_bytes() for p in several.rglob("*.csv")
    }
    assert main(["report", str(several)]) == 0
    for path, data in before.items():
        assert path.read_bytes() == data, path


def test_a_time_budget_reaches_each_models_fit(tmp_path):
    # 2dof on its own curve confirms its best in the first round, long before 60 s.
    out = tmp_path / "out"
    argv = ["synthetic_2dof", "--models", "2dof", "--starts", "4", "--budget", "60s"]
    assert main(["rank", *argv, "--holdout-bands", "0", "--out", str(out)]) == 0
    search = json.loads((out / "2dof" / "fit.json").read_text())["multistart"]
    assert (search["budget"], search["budget_s"], search["timed_out"]) == (None, 60.0, False)
    assert search["confirmations"] >= search["required"]


def test_unknown_model_is_one_line_before_any_fit(tmp_path):
    out = tmp_path / "out"
    done = subprocess.run(
        [sys.executable, "-m", "seatfit.cli", "rank", "demo", "--models", "2dof,12dof"]
        + ["--out", str(out)],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and done.stderr.startswith("seatfit: error: ")
    assert "unknown model '12dof'" in done.stderr and "Traceback" not in done.stderr
    assert not out.exists()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--models", "2dof,2dof"], "twice"),
        (["--criterion", "r2"], "unknown criterion 'r2'"),
        (["--holdout-bands", "1"], "--holdout-bands must be 0 (no hold-out error) or at least 2"),
        (["--holdout-bands", "0", "--criterion", "holdout"], "give --holdout-bands of at least 2"),
        (["--response", "tr_pelvis"], "no 'tr_pelvis' curve"),
        (["--starts", "0"], "--starts must be at least 1"),
        (["--workers", "0"], "workers must be at least 1"),
    ],
)
def test_bad_options_are_one_line(argv, message, tmp_path, capsys):
    assert main(["rank", "demo", *argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("seatfit: error: ")
    assert message in err
    assert not (tmp_path / "out").exists()


def test_empty_folder_is_one_line(tmp_path, capsys):
    assert main(["rank", str(tmp_path), "--out", str(tmp_path / "out")]) == 2
    assert "no data files in this folder" in capsys.readouterr().err
