"""A command's output folder is checked as its command line is read: an ``--out`` that
names a file, or a folder under a file, is one line and exit 2 before any data is read
or fitted (JAX is never imported); a write that fails later anyway is one line too."""

from __future__ import annotations

import errno
import subprocess
import sys

import pytest

from seatfit.cli import main

#: Every command that writes a folder, with the arguments of a real run of it.
COMMANDS = {
    "fit": ["fit", "synthetic_2dof", "2dof"],
    "rank": ["rank", "synthetic_2dof", "--models", "2dof"],
    "evaluate": ["evaluate", "synthetic_2dof", "2dof"],
    "cohort": ["cohort", "synthetic_2dof", "--models", "2dof"],
    "demo": ["demo"],
}


def _run_in_fresh_process(arguments):
    """``main(arguments)`` in a new interpreter: (exit status, stderr, whether JAX was
    imported)."""
    code = (
        "import sys; from seatfit.cli import main; code = main(sys.argv[1:]); "
        "print('jax' in sys.modules); sys.exit(code)"
    )
    done = subprocess.run(
        [sys.executable, "-c", code, *arguments], capture_output=True, text=True, timeout=120
    )
    return done.returncode, done.stderr, done.stdout.strip() == "True"


@pytest.mark.parametrize("command", list(COMMANDS))
def test_an_out_that_is_a_file_is_one_line_before_any_work(command, tmp_path):
    taken = tmp_path / "notes.txt"
    taken.write_text("keep me\n")
    code, err, jax_loaded = _run_in_fresh_process([*COMMANDS[command], "--out", str(taken)])
    assert code == 2, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("seatfit: error: "), err
    assert f"{taken}: is a file, not a folder" in lines[0]
    assert not jax_loaded, "the command started its work before checking --out"
    assert taken.read_text() == "keep me\n"  # an input is never touched
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


def test_an_out_under_a_file_names_the_file(tmp_path):
    taken = tmp_path / "notes.txt"
    taken.write_text("keep me\n")
    below = taken / "fit"
    code, err, jax_loaded = _run_in_fresh_process([*COMMANDS["fit"], "--out", str(below)])
    assert code == 2 and not jax_loaded, err
    assert f"{below}: cannot make this folder: '{taken}' is a file" in err
    assert err.count("\n") == 1


def test_a_new_folder_under_new_folders_is_accepted(tmp_path):
    # The check refuses only what cannot be made: a nested new folder is made by the
    # writers (here the run stops later, at the unknown model, having written nothing).
    code, err, _ = _run_in_fresh_process(
        ["fit", "synthetic_2dof", "3dof", "--out", str(tmp_path / "a" / "b" / "c")]
    )
    assert code == 2 and "unknown model '3dof'" in err, err
    assert not (tmp_path / "a").exists()


def test_a_write_that_fails_later_is_one_line(tmp_path, monkeypatch, capsys):
    import seatfit.reports

    def full_disk(figure, path, dpi=150):
        raise OSError(errno.ENOSPC, "No space left on device", str(path))

    monkeypatch.setattr(seatfit.reports, "save_figure", full_disk)
    target = tmp_path / "2dof.png"
    assert main(["draw", "2dof", "--out", str(target)]) == 2
    err = capsys.readouterr().err
    assert err == f"seatfit: error: {target}: No space left on device\n"


#: Every command that writes one file (or a file beside its table), with that option.
FILE_COMMANDS = {
    "draw": ["draw", "2dof", "--out"],
    "simulate": ["simulate", "2dof", "--out"],
    "simulate --plot": ["simulate", "2dof", "--out", "table.csv", "--plot"],
    "synth": ["synth", "2dof", "--out"],
}


@pytest.mark.parametrize("command", list(FILE_COMMANDS))
def test_a_file_under_a_file_names_the_file(command, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "notes.txt").write_text("keep me\n")
    figure = FILE_COMMANDS[command][0] == "draw" or "--plot" in command
    suffix = ".png" if figure else ".csv"
    target = f"notes.txt/sub/out{suffix}"
    assert main([*FILE_COMMANDS[command], target]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"seatfit: error: {target}: cannot make its folder: 'notes.txt' is a file; "
        "give a path under an existing folder\n"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]  # nothing written
    assert (tmp_path / "notes.txt").read_text() == "keep me\n"


@pytest.mark.parametrize("command", list(FILE_COMMANDS))
def test_a_file_that_is_a_folder_is_one_line(command, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    figure = FILE_COMMANDS[command][0] == "draw" or "--plot" in command
    folder = tmp_path / ("out.png" if figure else "out.csv")
    folder.mkdir()
    assert main([*FILE_COMMANDS[command], folder.name]) == 2
    err = capsys.readouterr().err
    assert err == (
        f"seatfit: error: {folder.name}: is a folder, not a file; "
        "give the name of a file to write\n"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == [folder.name]
    assert list(folder.iterdir()) == []
