"""The reference optima: a file anyone can check, merged so that the best known stays."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
from usage_errors import usage_error

from seatfit import datasets, models
from seatfit.benchmarks.reference import (
    ENTRY_KEYS,
    OUT,
    SCHEMA,
    SCHEMA_VERSION,
    SEARCH_KEYS,
    cost_at,
    main,
    merged,
    paths,
    reference_problem,
    table,
)
from seatfit.fitting._nesting import containment

#: The cost is a sum of squares of about 200 residuals of order 0.1-1, evaluated by
#: the same code on the same data: a re-evaluation differs by rounding, some 1e-15
#: relative per term. 1e-10 leaves room for another BLAS and still catches any change
#: of the data, the model or the stored values (their last printed digit is 1e-16).
REEVALUATION_RTOL = 1e-10


def _committed():
    if not OUT.is_file():
        pytest.fail(f"{OUT} is missing: run python -m seatfit.benchmarks.reference")
    return json.loads(OUT.read_text())


def test_the_committed_file_covers_every_bundled_pair():
    doc = _committed()
    assert (doc["schema"], doc["schema_version"]) == (SCHEMA, SCHEMA_VERSION)
    have = {(p["model"], p["dataset"]) for p in doc["pairs"]}
    assert have == {(m, d) for m in models.available() for d in datasets.available()}
    for entry in doc["pairs"]:
        assert all(k in entry for k in ENTRY_KEYS), entry["model"]
        assert entry["searches"], entry["model"]
        assert all(k in s for s in entry["searches"] for k in SEARCH_KEYS), entry["model"]
        # The entry's cost is the lowest its searches reached (they are rounded alike).
        assert entry["cost"] == min(s["cost"] for s in entry["searches"]), entry["model"]


def test_a_model_containing_another_has_no_higher_best_cost_on_any_dataset():
    """Where a higher order contains a lower one through the regions (``_nesting.py``:
    2dof in 4dof, 7dof and 11dof), its best known cost is at most the lower one's on
    every bundled dataset. The box keeps the inner links finite, so this is not implied
    by the embedding: a higher best above the lower one means its search missed."""
    cost = {(p["model"], p["dataset"]): p["cost"] for p in _committed()["pairs"]}
    pairs = [
        (lower, higher)
        for lower in models.available()
        for higher in models.available()
        if lower != higher and containment(models.load(lower), models.load(higher))
    ]
    assert pairs, "no bundled model contains another"
    for lower, higher in pairs:
        for dataset in datasets.available():
            assert cost[higher, dataset] <= cost[lower, dataset], (lower, higher, dataset)


def test_the_table_in_the_benchmarks_page_is_the_committed_file():
    """docs/benchmarks.md shows ``--table``'s output, with note marks after some cells."""
    page = Path(__file__).resolve().parents[1] / "docs" / "benchmarks.md"
    want = table(_committed()["pairs"]).splitlines()
    lines = [re.sub(r"[*†‡§¶‖]", "", line) for line in page.read_text().splitlines()]
    start = lines.index(want[0]) if want[0] in lines else pytest.fail("no table in the page")
    assert lines[start : start + len(want)] == want


@pytest.mark.parametrize("dataset", datasets.available())
def test_each_committed_cost_is_the_cost_at_its_values_on_the_bundled_data(dataset):
    for entry in _committed()["pairs"]:
        if entry["dataset"] != dataset:
            continue
        problem = reference_problem(entry["model"], dataset)
        assert entry["sha256"] == problem.data_sha256
        assert cost_at(problem, entry["values"]) == pytest.approx(
            entry["cost"], rel=REEVALUATION_RTOL
        )


def test_a_run_merges_so_that_the_lower_cost_stays(tmp_path, capsys):
    out = tmp_path / "ref.json"
    # Two seeds: the second seed's nested starts come from lower models only.
    argv = ["--models", "2dof", "--datasets", "synthetic_2dof", "--seeds", "0,1"]
    assert main([*argv, "--starts", "4", "--budget", "8", "--out", str(out)]) == 0
    (entry,) = json.loads(out.read_text())["pairs"]
    problem = reference_problem("2dof", "synthetic_2dof")
    assert cost_at(problem, entry["values"]) == pytest.approx(entry["cost"], rel=1e-14)

    (search,) = entry["searches"]
    assert search["cost"] == entry["cost"] and search["runs"] >= 4
    assert search["command"] == entry["command"] and "--confirmations" not in search["command"]

    # An earlier entry with a lower cost stays, one with a higher cost is replaced; the
    # searches of both are kept either way, so the file says how hard a pair was searched.
    earlier = {"command": "earlier", "runs": 16384, "seconds": 1.0, "confirmations": 0, "utc": None}
    lower = {**entry, "cost": entry["cost"] * (1 - 1e-3), "seed": 99}
    lower["searches"] = [{**earlier, "cost": lower["cost"]}]
    higher = {**entry, "cost": entry["cost"] * (1 + 1e-3), "seed": 99}
    higher["searches"] = [{**earlier, "cost": higher["cost"]}]
    both = lower["searches"] + entry["searches"]
    assert merged([lower], [entry], log=lambda line: None) == [{**lower, "searches": both}]
    both = higher["searches"] + entry["searches"]
    assert merged([higher], [entry], log=lambda line: None) == [{**entry, "searches": both}]
    # An entry for other data is dropped, with a line saying so.
    lines = []
    assert merged([{**entry, "sha256": "0" * 64}], [], log=lines.append) == []
    assert "data hash" in lines[0]

    # A second run into the same file keeps one entry per pair, with both searches;
    # --confirmations above the budget runs all of it (2 seeds of 8 design runs, plus
    # the swap rounds outside the budget).
    argv += ["--starts", "4", "--budget", "8", "--confirmations", "100", "--out", str(out)]
    assert main(argv) == 0
    (again,) = json.loads(out.read_text())["pairs"]
    assert [s["command"] for s in again["searches"]][0] == search["command"]
    assert again["searches"][1]["command"].endswith("--confirmations 100")
    assert again["searches"][1]["runs"] >= 2 * 8
    assert again["cost"] == min(s["cost"] for s in again["searches"])
    capsys.readouterr()

    # --table prints the file and fits nothing: its one cell names the cost, the
    # paths that reached it over both searches and the heaviest search's runs.
    written = out.read_text()
    assert main(["--table", "--out", str(out)]) == 0
    header, rule, row = capsys.readouterr().out.splitlines()
    assert header == "| dataset | 2dof |" and rule == "|---|---|"
    heaviest = max(s["runs"] for s in again["searches"])
    assert row == f"| synthetic_2dof | {again['cost']:.10g} ({paths(again)}; {heaviest:,}) |"
    assert out.read_text() == written


def test_paths_add_up_over_the_searches_that_reached_the_best():
    def search(cost, confirmations):
        return {"cost": cost, "confirmations": confirmations, "runs": 1}

    entry = {"cost": 1.0, "searches": [search(1.0, 2), search(1.0 + 5e-7, 3), search(1.1, 9)]}
    # The third search's best is 10 % higher: its 9 paths reached another optimum.
    assert paths(entry) == 5
    entry.update(model="4dof", dataset="demo")
    assert table([entry]).splitlines()[2] == "| demo | 1 (5; 1) |"


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--models", "3dof"], ["--models", "unknown 3dof"]),
        (["--datasets", "nope"], ["--datasets", "unknown nope"]),
        (["--seeds", "x"], ["--seeds", "integers"]),
        (["--starts", "8", "--budget", "4"], ["--budget 4", "at least one round"]),
        (["--confirmations", "0"], ["--confirmations 0", "at least 1"]),
        (["--table"], ["--table", "ref.json", "is not a file"]),
        (["--table", "--out", "{tmp}"], ["--table", "is not a file"]),
        (["--table", "--out", "{tmp}/empty.json"], ["--out", "empty.json", "searches (empty)"]),
        (["--out", "{tmp}/other.json"], ["--out", "other.json", "not a reference optima"]),
        (["--out", "{tmp}/other.json/ref.json"], ["--out", "other.json", "writable folder"]),
    ],
)
def test_bad_arguments_are_one_line_and_exit_2(argv, words, tmp_path, capsys):
    (tmp_path / "other.json").write_text('{"schema": "x"}\n')
    empty = {**_committed(), "pairs": [{**_committed()["pairs"][0], "searches": []}]}
    if "{tmp}/empty.json" in argv:
        (tmp_path / "empty.json").write_text(json.dumps(empty))
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "ref.json")]
    last = usage_error(main, argv, capsys)
    assert all(w in last for w in words), last
    # Nothing written, and the given file untouched.
    assert sorted(p.name for p in tmp_path.iterdir() if p.name != "empty.json") == ["other.json"]
    assert (tmp_path / "other.json").read_text() == '{"schema": "x"}\n'
