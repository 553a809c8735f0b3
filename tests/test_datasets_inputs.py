"""What a data argument names: a bundled name wins over a local file or folder of that
name (such as the output folder of ``seatfit rank demo --out demo``), ``./name`` and a
Path name the local one; ``rank`` reads its inputs by the cohort's rules."""

from __future__ import annotations

from pathlib import Path

import pytest

from seatfit import datasets
from seatfit.cli import main


@pytest.fixture
def shadowing_folder(tmp_path, monkeypatch):
    """A working directory holding a folder ``demo`` with a ranking's CSV in it, as
    ``seatfit rank demo --out demo`` leaves: not a data file."""
    monkeypatch.chdir(tmp_path)
    folder = tmp_path / "demo"
    folder.mkdir()
    (folder / "ranking.csv").write_text("rank,model\n1,4dof\n", encoding="utf-8")
    return folder


def test_a_bundled_name_is_the_bundled_dataset_beside_a_folder_of_that_name(shadowing_folder):
    assert datasets.expand("demo") == ["demo"]
    assert datasets.resolve("demo").sha256() == datasets.load("demo").sha256()
    (item,) = datasets.resolve_many(["demo"])
    assert item.error is None and item.dataset.sha256() == datasets.load("demo").sha256()


def test_dot_slash_and_a_path_name_the_local_folder(shadowing_folder):
    assert datasets.expand("./demo") == [Path("demo") / "ranking.csv"]
    assert datasets.expand(Path("demo")) == [Path("demo") / "ranking.csv"]
    (item,) = datasets.resolve_many(["./demo"])
    assert item.dataset is None and "unknown column 'rank'" in str(item.error)


def test_inspect_and_rank_read_the_bundled_dataset_beside_the_folder(shadowing_folder, capsys):
    assert main(["inspect", "demo"]) == 0
    assert datasets.load("demo").summary() in capsys.readouterr().out
    # A bad option stops rank after its inputs are read and checked, before any fit:
    # the message is the option's, not the folder's ranking.csv.
    assert main(["rank", "demo", "--response", "tr_pelvis", "--out", "out"]) == 2
    err = capsys.readouterr().err
    assert "no 'tr_pelvis' curve" in err and "ranking.csv" not in err
    assert not Path("out").exists()


def test_rank_refuses_one_dataset_named_twice(tmp_path, capsys):
    copy = tmp_path / "copy.csv"
    datasets.write(datasets.load("synthetic_2dof"), copy)
    argv = ["rank", "synthetic_2dof", str(copy), "--models", "2dof", "--out", str(tmp_path / "o")]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "one dataset named twice" in err and str(copy) in err
    assert not (tmp_path / "o").exists()


def test_rank_takes_a_bundled_cohort_and_labels_by_subject(tmp_path):
    from seatfit.cli._rank import resolve_inputs

    labelled = resolve_inputs(["demo_subjects"])
    files = datasets.cohort_files("demo_subjects")
    assert list(labelled) == [f"subject_{n:02d}" for n in range(1, len(files) + 1)]
    assert [d.sha256() for d in labelled.values()] == [datasets.read(f).sha256() for f in files]
