"""The reference optima: a file anyone can check, merged so that the best known stays."""

from __future__ import annotations

import json

import pytest
from usage_errors import usage_error

from seatfit import datasets, models
from seatfit.benchmarks.reference import (
    ENTRY_KEYS,
    OUT,
    SCHEMA,
    SCHEMA_VERSION,
    cost_at,
    main,
    merged,
    reference_problem,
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

    # An earlier entry with a lower cost stays, one with a higher cost is replaced.
    lower = {**entry, "cost": entry["cost"] * (1 - 1e-3), "seed": 99}
    higher = {**entry, "cost": entry["cost"] * (1 + 1e-3), "seed": 99}
    assert merged([lower], [entry], log=lambda line: None) == [lower]
    assert merged([higher], [entry], log=lambda line: None) == [entry]
    # An entry for other data is dropped, with a line saying so.
    lines = []
    assert merged([{**entry, "sha256": "0" * 64}], [], log=lines.append) == []
    assert "data hash" in lines[0]

    # A second run into the same file keeps one entry per pair.
    assert main([*argv, "--starts", "4", "--budget", "8", "--out", str(out)]) == 0
    assert len(json.loads(out.read_text())["pairs"]) == 1
    capsys.readouterr()


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--models", "3dof"], ["--models", "unknown 3dof"]),
        (["--datasets", "nope"], ["--datasets", "unknown nope"]),
        (["--seeds", "x"], ["--seeds", "integers"]),
        (["--starts", "8", "--budget", "4"], ["--budget 4", "at least one round"]),
        (["--out", "{tmp}/other.json"], ["--out", "other.json", "not a reference optima"]),
        (["--out", "{tmp}/other.json/ref.json"], ["--out", "other.json", "writable folder"]),
    ],
)
def test_bad_arguments_are_one_line_and_exit_2(argv, words, tmp_path, capsys):
    (tmp_path / "other.json").write_text('{"schema": "x"}\n')
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    if "--out" not in argv:
        argv += ["--out", str(tmp_path / "ref.json")]
    last = usage_error(main, argv, capsys)
    assert all(w in last for w in words), last
    # Nothing written, and the given file untouched.
    assert sorted(p.name for p in tmp_path.iterdir()) == ["other.json"]
    assert (tmp_path / "other.json").read_text() == '{"schema": "x"}\n'
