"""The helper-process benchmark's table and command line (its runs are whole
``seatfit fit`` processes, measured by running it: ``docs/search-history.md``)."""

from __future__ import annotations

import pytest
from usage_errors import usage_error

from seatfit.benchmarks.fit_workers import main, table


def _pair(same: bool) -> dict:
    return {
        "model": "11dof",
        "dataset": "demo",
        "same_results": same,
        "seconds": {"1": [70.0, 60.0, 80.0], "2": [50.0, 45.0, 55.0]},
        "median_seconds": {"1": 70.0, "2": 50.0},
        "ratio_to_first": {"1": 1.0, "2": 50.0 / 70.0},
    }


def test_the_table_has_a_row_per_worker_count_and_flags_a_changed_result():
    rows = table([_pair(True)]).splitlines()[2:]
    assert rows == [
        "| 11dof | demo | 1 | 70.0 | 1.00 | 70.0, 60.0, 80.0 | yes |",
        "| 11dof | demo | 2 | 50.0 | 0.71 | 50.0, 45.0, 55.0 | yes |",
    ]
    assert all(row.endswith("| NO |") for row in table([_pair(False)]).splitlines()[2:])


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--models", "3dof"], ["--models", "unknown 3dof"]),
        (["--datasets", "nope"], ["--datasets", "unknown nope"]),
        (["--workers", "0,2"], ["--workers", "at least 1"]),
        (["--repeats", "0"], ["--repeats", "at least 1"]),
        (["--out", "{tmp}/bad.json"], ["--out", "writable folder"]),
    ],
)
def test_bad_arguments_are_one_line_and_exit_2(argv, words, tmp_path, capsys):
    (tmp_path / "bad.json").write_text("{}\n")
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "out")]
    last = usage_error(main, argv, capsys)
    assert all(w in last for w in words), last
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.json"]
