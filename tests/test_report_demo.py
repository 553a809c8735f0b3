"""The demo ranking and its report: tables equal the saved numbers, a real browser shows
every figure with no network access, and ``seatfit report`` rewrites the same tables.

One ``seatfit demo`` run (in this process, so JAX compiles once) is shared by the module.
"""

from __future__ import annotations

import csv
import json
import math
import re
import shutil
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from seatfit import models
from seatfit.cli import main
from seatfit.reports import PRECISION

ARTIFACTS = Path(__file__).parent / "artifacts"
CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
MODELS = models.available()
#: One round of few starts and few bands keep the four fits and their hold-out refits
#: quick; the tables' agreement with fit.json does not depend on how good the fits are.
DEMO_ARGS = ("--starts", "3", "--budget", "3", "--holdout-bands", "2", "--points", "40")
TABLES = ("ranking.md", "ranking.tex", "ranking.csv")


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    out = tmp_path_factory.mktemp("demo") / "out"
    assert main(["demo", "--out", str(out), *DEMO_ARGS]) == 0
    return out


# ------------------------------------------------------------------ reading the outputs


class _Tables(HTMLParser):
    """Cell texts of every <table> with an id, and the src of every <img>."""

    def __init__(self):
        super().__init__()
        self.tables: dict[str, list[list[str]]] = {}
        self.images: list[str] = []
        self._table = None
        self._cell = None

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "table" and "id" in attrs:
            self._table = self.tables.setdefault(attrs["id"], [])
        elif tag == "tr" and self._table is not None:
            self._table.append([])
        elif tag in ("td", "th") and self._table is not None:
            self._cell = []
        elif tag == "img":
            self.images.append(attrs.get("src", ""))

    def handle_endtag(self, tag):
        if tag == "table":
            self._table = None
        elif tag in ("td", "th") and self._cell is not None:
            self._table[-1].append("".join(self._cell).strip())
            self._cell = None

    def handle_data(self, data):
        if self._cell is not None:
            self._cell.append(data)


def html_tables(path: Path) -> _Tables:
    parser = _Tables()
    parser.feed(path.read_text(encoding="utf-8"))
    return parser


def markdown_rows(path: Path) -> list[list[str]]:
    """Header and body rows of the pipe table (the separator row dropped)."""
    lines = [ln for ln in path.read_text(encoding="utf-8").splitlines() if ln.startswith("|")]
    rows = [[c.strip() for c in ln.strip("|").split(" | ")] for ln in lines]
    return [rows[0]] + rows[2:]


def decode(value):
    return {"Infinity": math.inf, "-Infinity": -math.inf, "NaN": math.nan}.get(value, value)


def saved_value(column: str, fit: dict, row: dict):
    """The full-precision number behind a ranking cell: from fit.json where it lives
    there, else (hold-out error, Akaike quantities, rank) from ranking.json."""
    goodness = fit["goodness"][0]
    if column in goodness:
        return decode(goodness[column])
    if column in ("aic", "aicc", "bic", "free_parameters"):
        return decode(fit["criteria"][column])
    if column == "dof":
        return fit["dof"]
    if column == "identifiability":
        ident = fit["identifiability"]
        return f"{ident['rank']}/{ident['free_parameters']}"
    if column == "model":
        return fit["model"]
    return decode(row[column])


def assert_cell_shows(cell: str, value, column: str):
    """``cell`` is ``value`` at the documented precision of ``column``."""
    if column not in PRECISION:
        assert cell == str(value), (column, cell, value)
        return
    if isinstance(value, float) and not math.isfinite(value):
        assert cell == ("nan" if math.isnan(value) else ("inf" if value > 0 else "-inf"))
        return
    style, digits = PRECISION[column]
    shown = float(cell)
    if style == "fixed":
        assert re.fullmatch(rf"-?\d+\.\d{{{digits}}}", cell), (column, cell)
        half_unit = 0.5 * 10.0**-digits
    else:
        significant = re.sub(r"e.*$", "", cell).lstrip("-").replace(".", "").lstrip("0")
        assert len(significant) <= digits, (column, cell)
        half_unit = 0.5 * 10.0 ** (math.floor(math.log10(abs(value))) - digits + 1) if value else 0
    # Rounding to the shown digits moves a value by at most half a unit in the last place;
    # the 1e-9 relative slack covers the binary representation of the decimal string.
    assert abs(shown - value) <= half_unit * (1 + 1e-9) + 1e-12 * abs(value), (column, cell, value)


# ------------------------------------------------------------------------------- tests


def test_demo_ranks_all_four_models_to_the_end(demo):
    ranking = json.loads((demo / "ranking.json").read_text())
    assert sorted(r["model"] for r in ranking["rows"]) == sorted(MODELS)
    assert sorted(r["rank"] for r in ranking["rows"]) == [1, 2, 3, 4]
    for name in MODELS:
        fit = json.loads((demo / name / "fit.json").read_text())
        assert fit["model"] == name and fit["dataset"]["name"] == "demo"
        assert (demo / name / "fit.png").is_file() and (demo / name / "parameters.csv").is_file()
    for kind in ("comparison", *(f"{m}_{k}" for m in MODELS for k in ("segments", "multistart"))):
        for suffix in ("png", "svg"):
            assert (demo / "figures" / f"{kind}.{suffix}").stat().st_size > 1000
    assert (demo / "simulated" / "seat_to_head_comparison.png").is_file()


def test_demo_writes_report_tables_and_simulated_curves_for_every_model(demo):
    assert (demo / "report.html").stat().st_size > 10_000
    for table in ("ranking.csv", "ranking.md", "ranking.tex", "ranking.json"):
        assert (demo / table).stat().st_size > 0, table
    simulated = {p.name for p in (demo / "simulated").iterdir()}
    points = int(DEMO_ARGS[DEMO_ARGS.index("--points") + 1])
    for name in MODELS:
        assert {f"{name}_simulated.csv", f"{name}_segments.png", f"{name}_schematic.png"} <= (
            simulated
        )
        with open(demo / "simulated" / f"{name}_simulated.csv", newline="") as f:
            header, *rows = list(csv.reader(f))
        assert np.array(rows, dtype=float).shape == (points, len(header))
    # The models' files and the comparison figure (checked above), nothing else.
    assert len(simulated) == 3 * len(MODELS) + 1


def test_html_and_markdown_tables_show_the_saved_numbers(demo):
    ranking = json.loads((demo / "ranking.json").read_text())
    rows = {r["model"]: r for r in ranking["rows"]}
    fits = {m: json.loads((demo / m / "fit.json").read_text()) for m in MODELS}
    html_rows = html_tables(demo / "report.html").tables["ranking-table"]
    md_rows = markdown_rows(demo / "ranking.md")
    csv_lines = (demo / "ranking.csv").read_text().splitlines()
    columns = csv_lines[0].split(",")
    # One formatter: the three renderings hold the same cells.
    assert html_rows[1:] == md_rows[1:] == [line.split(",") for line in csv_lines[1:]]
    assert html_rows[0] == md_rows[0]
    assert len(md_rows) - 1 == len(MODELS)
    for cells in md_rows[1:]:
        model = cells[columns.index("model")]
        for column, cell in zip(columns, cells, strict=True):
            assert_cell_shows(cell, saved_value(column, fits[model], rows[model]), column)
    # The Akaike quantities recomputed from the AICc in each fit.json.
    aicc = {m: decode(f["criteria"]["aicc"]) for m, f in fits.items()}
    best = min(aicc.values())
    total = sum(math.exp(-(a - best) / 2) for a in aicc.values())
    for cells in md_rows[1:]:
        model = cells[columns.index("model")]
        assert_cell_shows(cells[columns.index("delta_aicc")], aicc[model] - best, "delta_aicc")
        weight = math.exp(-(aicc[model] - best) / 2) / total
        assert_cell_shows(cells[columns.index("akaike_weight")], weight, "akaike_weight")


def test_report_is_self_contained(demo):
    text = (demo / "report.html").read_text(encoding="utf-8")
    parsed = html_tables(demo / "report.html")
    # A comparison figure plus five figures per model, all embedded.
    assert len(parsed.images) == 1 + 5 * len(MODELS)
    assert all(src.startswith("data:image/png;base64,") for src in parsed.images)
    assert "<script" not in text.lower()
    assert not re.search(r"""(src|href)\s*=\s*["'](?!data:)""", text, re.I)
    assert "url(" not in text
    for section in ("dataset", "ranking", "comparison", "provenance"):
        assert f'id="{section}"' in text
    for name in MODELS:
        assert f'id="model-{name}"' in text
    fit = json.loads((demo / "4dof" / "fit.json").read_text())
    assert fit["dataset"]["sha256"] in text


def test_report_command_rewrites_identical_tables_without_refitting(demo, tmp_path, monkeypatch):
    from seatfit.fitting import _fit, _rank

    def no_fitting(*args, **kwargs):
        raise AssertionError("seatfit report refitted")

    monkeypatch.setattr(_fit, "minimize", no_fitting)
    monkeypatch.setattr(_rank, "fit_problem", no_fitting)
    before = {name: (demo / name).read_bytes() for name in (*TABLES, "report.html")}
    fits = {m: (demo / m / "fit.json").read_bytes() for m in MODELS}
    elsewhere = tmp_path / "again" / "report.html"
    assert main(["report", str(demo), "--out", str(elsewhere)]) == 0
    assert main(["report", str(demo)]) == 0
    for name, data in before.items():
        assert (demo / name).read_bytes() == data, name
        assert (elsewhere.parent / name).read_bytes() == data, name
    assert {m: (demo / m / "fit.json").read_bytes() for m in MODELS} == fits
    assert (elsewhere.parent / "figures" / "comparison.svg").is_file()


def headless_chromium(tmp_path: Path):
    """A headless Chromium driver that logs every network request, its request detector
    checked on a control page (which also drains the log of the browser's start page).
    The caller quits it."""
    missing = [str(p) for p in (CHROMIUM, CHROMEDRIVER) if not p.exists()]
    if missing:
        pytest.fail(
            f"{', '.join(missing)} missing: the report is checked in a real browser; "
            "`.ci/run` installs them (apt-get install -y chromium chromium-driver)"
        )
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in (
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--window-size=1280,1800",
        f"--user-data-dir={tmp_path / 'profile'}",
    ):
        options.add_argument(flag)
    options.set_capability("goog:loggingPrefs", {"performance": "ALL"})
    driver = webdriver.Chrome(service=Service(str(CHROMEDRIVER)), options=options)
    try:
        # The detector first: a page with one external image must show up as a request.
        control = tmp_path / "control.html"
        control.write_text('<img src="http://127.0.0.1:9/x.png">', encoding="utf-8")
        driver.get(control.as_uri())
        assert "http://127.0.0.1:9/x.png" in requested_urls(driver)
    except BaseException:
        driver.quit()
        raise
    return driver


def test_report_in_headless_chromium(demo, tmp_path):
    driver = headless_chromium(tmp_path)
    try:
        report = demo / "report.html"
        driver.get(report.as_uri())
        images = driver.execute_script(
            "return Array.from(document.images).map(i => [i.complete, i.naturalWidth, "
            "i.naturalHeight]);"
        )
        assert len(images) == 1 + 5 * len(MODELS)
        assert all(done and width > 0 and height > 0 for done, width, height in images), images
        rows = driver.execute_script(
            "return Array.from(document.querySelectorAll('#ranking-table tbody tr'))"
            ".map(r => r.dataset.model);"
        )
        assert sorted(rows) == sorted(MODELS)
        resources = driver.execute_script(
            "return performance.getEntriesByType('resource').map(e => e.name);"
        )
        assert all(name.startswith("data:") for name in resources), resources
        urls = requested_urls(driver)
        assert [u for u in urls if not u.startswith("data:")] == [report.as_uri()], urls
        ARTIFACTS.mkdir(exist_ok=True)
        assert driver.save_screenshot(str(ARTIFACTS / "report.png"))
    finally:
        driver.quit()


def requested_urls(driver) -> list[str]:
    """URLs of every network request since the last call (Chrome's performance log)."""
    urls = []
    for entry in driver.get_log("performance"):
        message = json.loads(entry["message"])["message"]
        if message["method"] == "Network.requestWillBeSent":
            urls.append(message["params"]["request"]["url"])
    return urls


# ------------------------------------------------------------------------- bad input


def test_report_of_a_missing_folder_is_one_line(tmp_path, capsys):
    assert main(["report", str(tmp_path / "nowhere")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("seatfit: error: ")
    assert "no such result folder" in err and "Traceback" not in err


def test_report_of_a_folder_without_ranking_is_one_line(tmp_path, capsys):
    assert main(["report", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "no ranking.json here" in err


def test_fit_json_of_another_schema_version_is_one_line(demo, tmp_path, capsys):
    copy = tmp_path / "copy"
    shutil.copytree(demo, copy)
    path = copy / "4dof" / "fit.json"
    body = json.loads(path.read_text())
    body["schema_version"] = 99
    path.write_text(json.dumps(body))
    assert main(["report", str(copy)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("seatfit: error: ")
    assert "schema version 99" in err and "4dof" in err
