"""``seatfit cohort`` from the command line: the bundled cohort, failures listed in
errors.csv without stopping the others, one-line errors, and the cohort page in a real
browser (self-contained: no request leaves the page)."""

from __future__ import annotations

import csv
from dataclasses import replace
from pathlib import Path

import pytest
from test_cohort import ARGS, make_subjects
from test_report_demo import headless_chromium, html_tables, requested_urls

from seatfit import datasets
from seatfit.cli import main
from seatfit.fitting import _executors

MODELS = ("4dof", "2dof")
SUBJECT_01 = datasets.cohort_files("demo_subjects")[0]
#: Subjects of the cohort shown (test_cohort.py's first ones).
SHOWN = 4


def read_csv(path: Path) -> list[dict[str, str]]:
    with path.open(encoding="utf-8", newline="") as handle:
        return list(csv.DictReader(handle))


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The cohort of test_cohort.py's subjects, plus a broken file and a file without
    apparent mass (the same shapes as there, so that the compiled fits are reused when
    both modules run in one session)."""
    paths, _ = make_subjects(tmp_path_factory.mktemp("subjects"))
    folder = tmp_path_factory.mktemp("inputs")
    broken = folder / "broken.csv"
    broken.write_text("frequency_hz,stht\n1.0,1.0\n2.0,nan\n", encoding="utf-8")
    full = datasets.read(paths[0])
    stht_only = replace(
        full,
        responses=(full.response("stht"),),
        metadata=replace(full.metadata, name="stht_only", extra={}),
    )
    datasets.write(stht_only, folder / "stht_only.csv")
    out = tmp_path_factory.mktemp("cohort") / "out"
    code = main(["cohort", *paths[:SHOWN], str(broken), str(folder / "stht_only.csv"), *ARGS,
                 "--workers", "1", "--out", str(out)])  # fmt: skip
    assert code == 0
    return out


def test_failures_are_listed_not_fatal(run):
    rows = read_csv(run / "cohort.csv")
    subjects = [f"s{i:02d}" for i in range(1, SHOWN + 1)]
    assert [r["dataset"] for r in rows] == [s for s in subjects for _ in MODELS]
    errors = read_csv(run / "errors.csv")
    assert [(e["dataset"], e["model"], e["stage"]) for e in errors] == [
        ("broken", "", "read"),
        ("stht_only", "4dof", "setup"),
        ("stht_only", "2dof", "setup"),
    ]
    assert "row 3" in errors[0]["error"] and "apparent_mass" in errors[1]["error"]
    wins = read_csv(run / "wins.csv")
    assert sum(int(w["first"]) for w in wins) == SHOWN


def test_bundled_cohort_from_a_fresh_clone(tmp_path, capsys):
    out = tmp_path / "demo"
    argv = ["cohort", "demo_subjects", "--models", "2dof", "--starts", "1", "--workers", "1"]
    assert main([*argv, "--out", str(out)]) == 0
    assert "12 datasets x 1 models: 12 fitted, 0 reused" in capsys.readouterr().out
    labels = [r["dataset"] for r in read_csv(out / "cohort.csv")]
    assert labels == [f"subject_{i:02d}" for i in range(1, 13)]
    assert (out / "report.html").is_file() and read_csv(out / "errors.csv") == []


def test_cohort_page_in_headless_chromium(run, tmp_path):
    tables = html_tables(run / "report.html").tables
    wins = {r["model"]: r for r in read_csv(run / "wins.csv")}
    body = tables["wins-table"][1:]
    assert [[row[0], row[2]] for row in body] == [[m, wins[m]["first"]] for m in MODELS]
    driver = headless_chromium(tmp_path)
    try:
        page = run / "report.html"
        driver.get(page.as_uri())
        images = driver.execute_script(
            "return Array.from(document.images).map(i => [i.complete, i.naturalWidth]);"
        )
        # The small multiples, then one distribution figure per model.
        assert len(images) == 1 + len(MODELS)
        assert all(done and width > 0 for done, width in images), images
        rows = driver.execute_script(
            "return Array.from(document.querySelectorAll('#wins-table tbody tr'))"
            ".map(r => r.dataset.model);"
        )
        assert rows == list(MODELS)
        text = driver.find_element("tag name", "body").text
        assert "3 failed (errors.csv)" in text
        urls = requested_urls(driver)
        assert [u for u in urls if not u.startswith("data:")] == [page.as_uri()], urls
    finally:
        driver.quit()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["demo_subjects", "--models", "4dof,5dof"], "unknown model"),
        (["no_such_file.csv"], "none of the 1 datasets could be read"),
        (["demo_subjects", "--starts", "0"], "--starts must be at least 1"),
        (["demo_subjects", "--budget", "60s"], "--budget (seconds) is not offered for a cohort"),
        (["demo_subjects", "--scheduler", "tcp://127.0.0.1:9"], "cannot reach the Dask scheduler"),
        # One subject counted twice would give the population an SD of 0 between them.
        (["synthetic_2dof", "synthetic_2dof"], "synthetic_2dof: is named twice"),
        (["demo_subjects", str(SUBJECT_01)], f"{SUBJECT_01}: is named twice"),
    ],
)
def test_mistakes_are_one_line(argv, message, tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(_executors, "CONNECT_TIMEOUT_S", 2)
    assert main(["cohort", *argv, "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.startswith("seatfit: error: ") and err.count("\n") == 1, err
    assert message in err and "Traceback" not in err
