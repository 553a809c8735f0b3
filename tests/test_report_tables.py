"""The table renderings on hand-made rows: rounding, escaping, quoting, the summary."""

from __future__ import annotations

import csv
import io
import math
from dataclasses import replace
from types import SimpleNamespace

import pytest

from seatfit.fitting import Ranking
from seatfit.reports import (
    format_value,
    formatted_ranking,
    ranking_csv,
    ranking_latex,
    ranking_markdown,
    ranking_text,
)
from seatfit.reports._tables import (
    TERMINAL_COLUMNS,
    TERMINAL_WIDTH,
    summary_dataframe,
    summary_table,
)
from seatfit.results import COLUMNS


def row(model: str, rank: int, aicc: float) -> dict:
    values = dict.fromkeys(COLUMNS, 0.5)
    values.update(
        rank=rank,
        model=model,
        dof=2,
        free_parameters=4,
        aicc=aicc,
        identifiability="3/4",
        akaike_weight=1.5e-7,
    )
    return values


def ranking(rows, name="d") -> Ranking:
    return Ranking(
        dataset={"name": name, "sha256": "ab" * 32},
        criterion="aicc",
        responses=("stht",),
        holdout_bands=3,
        seed=0,
        starts=4,
        rows=tuple(rows),
        results={},
        versions={},
    )


@pytest.mark.parametrize(
    ("column", "value", "shown"),
    [
        ("aicc", -0.001, "0.00"),  # no "-0.00"
        ("aicc", -311.054, "-311.05"),
        ("aicc", math.inf, "inf"),
        ("bic", -math.inf, "-inf"),
        ("rmse", math.nan, "nan"),
        ("akaike_weight", 1.234e-7, "1.23e-07"),
        ("rmse", 0.0095444, "0.009544"),
        ("fit_percent", 97.875, "97.88"),
        ("rank", 3.0, "3"),
        ("identifiability", "6/8", "6/8"),
    ],
)
def test_format_value(column, value, shown):
    assert format_value(column, value) == shown


def test_latex_escapes_names_and_typesets_minus_and_infinity():
    text = ranking_latex(ranking([row("my_model&co", 1, -5.0), row("b", 2, math.inf)]))
    assert "my\\_model\\&co" in text and "$-5.00$" in text and "$\\infty$" in text
    assert text.count("\\toprule") == text.count("\\midrule") == text.count("\\bottomrule") == 1
    body = text.split("\\midrule\n")[1].split("\\bottomrule")[0].strip().splitlines()
    assert len(body) == 2 and all(line.count(" & ") == len(COLUMNS) - 1 for line in body)
    assert "²" not in text  # the caption's R² is typeset, not left as a raw character


def test_markdown_escapes_pipes_and_has_one_line_per_model():
    text = ranking_markdown(ranking([row("a|b", 1, 1.0), row("c", 2, 2.0)]))
    lines = [ln for ln in text.splitlines() if ln.startswith("|")]
    assert len(lines) == 2 + 2
    assert "a\\|b" in lines[2]
    assert all(ln.count(" | ") == len(COLUMNS) - 1 for ln in lines if "a\\|b" not in ln)


def test_csv_quotes_and_reads_back():
    text = ranking_csv(ranking([row('odd, "name"', 1, 1.0)]))
    header, cells = list(csv.reader(io.StringIO(text)))
    assert header == list(COLUMNS)
    assert cells[COLUMNS.index("model")] == 'odd, "name"'
    assert cells[COLUMNS.index("akaike_weight")] == "1.5e-07"


def test_the_formatted_ranking_frame_holds_the_cells_in_rank_order():
    # Rows given out of rank order: the frame is ordered by rank, as every table is.
    frame = formatted_ranking(ranking([row("second", 2, -300.0), row("first", 1, -311.054)]))
    assert list(frame.columns) == list(COLUMNS)
    assert list(frame["model"]) == ["first", "second"]
    assert list(frame["aicc"]) == ["-311.05", "-300.00"]
    assert list(frame["akaike_weight"]) == ["1.5e-07", "1.5e-07"]


def test_summary_marks_a_model_missing_on_a_dataset():
    rankings = {
        "x": ranking([row("2dof", 2, 1.0), row("4dof", 1, 0.0)], "x"),
        "y": ranking([row("2dof", 1, 1.0)], "y"),
    }
    table = summary_table(rankings)
    assert table.rows == (("2dof", "2", "1"), ("4dof", "1", "-"))
    frame = summary_dataframe(rankings)
    assert frame.loc["2dof", "y"] == 1 and frame["y"].isna().sum() == 1


def test_terminal_ranking_fits_the_width_and_shows_the_saved_cells():
    rows = []
    for i, (model, aicc) in enumerate([("11dof", -314.58), ("4dof", -303.5), ("7dof", -302.6)]):
        r = row(model, i + 1, aicc)
        r.update(delta_aicc=aicc + 314.58, holdout_error=1.248e-3 * (i + 1))
        r.update(confirmed="NO (1 of 3)" if i != 1 else "yes (5)", fit_percent=97.875)
        rows.append(r)
    text = ranking_text(ranking(rows, name="a-long-dataset-name-" * 4))
    lines = text.splitlines()
    assert max(len(line) for line in lines) <= TERMINAL_WIDTH
    table = lines[lines.index("") + 1 :]
    assert table[0].split()[:2] == ["rank", "model"] and "confirmed" in table[0]
    for line, r in zip(table[1:], rows, strict=True):
        position = 0
        for column in TERMINAL_COLUMNS:  # every cell, in this order, as the files show it
            position = line.index(format_value(column, r[column]), position)


def test_the_verdict_names_an_unconfirmed_optimum_and_what_to_do():
    def result(confirmed):
        return SimpleNamespace(multistart=SimpleNamespace(confirmed=confirmed, required=3))

    rows = [row("11dof", 1, -317.3), row("4dof", 2, -303.5)]
    rows[1].update(delta_aicc=13.8)
    results = {"11dof": result(False), "4dof": result(True)}
    (line,) = [v for v in replace(ranking(rows), results=results).verdict if "confirmed" in v]
    assert line.startswith("The optimum of 11dof is not confirmed by 3 independent paths")
    assert line.endswith(
        "rank again with other seeds and a larger budget, and compare, "
        "before relying on this ranking."
    )
