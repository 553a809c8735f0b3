"""What a data argument names: a bundled name wins over a local file or folder of that
name (such as the output folder of ``seatfit rank demo --out demo``), ``./name`` and a
Path name the local one; ``rank`` reads its inputs by the cohort's rules."""

from __future__ import annotations

from pathlib import Path

import pytest

from seatfit import DatasetError, datasets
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
    with pytest.warns(datasets.DatasetWarning, match="'demo' is the bundled dataset"):
        assert datasets.resolve("demo").sha256() == datasets.load("demo").sha256()
    with pytest.warns(datasets.DatasetWarning, match="'demo' is the bundled dataset"):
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
    warning, error = capsys.readouterr().err.splitlines()
    assert warning.startswith("seatfit: warning: 'demo' is the bundled dataset")
    assert "no 'tr_pelvis' curve" in error and "ranking.csv" not in error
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


def test_the_shadowed_local_folder_is_named_in_a_warning(shadowing_folder):
    with pytest.warns(datasets.DatasetWarning, match=r"'demo' is the bundled dataset; .* ./demo"):
        datasets.resolve("demo")


def test_a_path_object_is_always_a_path(shadowing_folder):
    with pytest.raises(DatasetError, match=r"^demo: is a directory, not a data file"):
        datasets.resolve(Path("demo"))
    # The message keeps the spelling given.
    with pytest.raises(DatasetError, match=r"^\./demo: is a directory, not a data file"):
        datasets.resolve("./demo")


@pytest.mark.parametrize(
    ("name", "message"),
    [
        ("dmeo", "dmeo: no bundled dataset or file of this name; did you mean 'demo'?"),
        ("demo_subjects", "demo_subjects: is a bundled cohort (several datasets), not one"),
        ("nothing_like_it", "nothing_like_it: no bundled dataset or file of this name; seatfit"),
        ("missing.csv", "missing.csv: no such file"),
    ],
)
def test_a_name_that_is_no_dataset_says_what_it_is(name, message, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(DatasetError) as caught:
        datasets.resolve(name)
    assert caught.value.line().startswith(message)


def test_a_dataset_named_twice_by_the_same_path_says_so(tmp_path, capsys):
    folder = tmp_path / "d"
    folder.mkdir()
    datasets.write(datasets.load("synthetic_2dof"), folder / "a.csv")
    with pytest.raises(DatasetError, match=r"a\.csv: is named twice; name each dataset once"):
        datasets.resolve_many([str(folder), str(folder / "a.csv")])
