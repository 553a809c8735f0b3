"""``seatfit evaluate``: goodness of fit of given parameters, without fitting.

A saved fit's own parameters on its own data reproduce its goodness-of-fit table
exactly (the same code computes both); the 4dof literature preset on the ISO 5982
curve gives the numbers of an independent numpy computation; the CLI writes rank's
tables and figure, and refuses bad arguments in one line."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from seatfit import datasets, models
from seatfit.cli import main
from seatfit.fitting import FitResult, evaluate, fit
from seatfit.reports import ranking_csv

RESPONSES = ("stht", "apparent_mass")


@pytest.fixture(scope="module")
def saved_fit(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fit")
    result = fit("4dof", "synthetic_4dof", responses=RESPONSES, starts=2, seed=0)
    result.save(folder / "fit.json")
    return result, folder / "fit.json"


def test_own_parameters_reproduce_the_fit_exactly(saved_fit, tmp_path, capsys):
    result, path = saved_fit
    out = tmp_path / "eval"
    code = main(
        [
            "evaluate",
            "synthetic_4dof",
            "--values",
            str(path),
            "--response",
            ",".join(RESPONSES),
            "--out",
            str(out),
        ]
    )
    capsys.readouterr()
    assert code == 0
    saved = json.loads((out / "evaluation.json").read_text())
    (entry,) = saved["parameter_sets"].values()
    # Every goodness-of-fit number of every response, bit for bit (JSON floats are
    # shortest-repr, so they read back exactly).
    assert entry["goodness"] == [g.to_dict() for g in FitResult.load(path).goodness]
    assert entry["goodness"] == [g.to_dict() for g in result.goodness]
    # The criteria from the same RSS, recomputed from the parameters: the same to
    # rounding (the engine's residual and a fresh evaluation may differ in the last bit).
    for name, value in result.criteria.to_dict().items():
        assert entry["criteria"][name] == pytest.approx(value, rel=1e-12, abs=1e-12), name
    assert entry["criteria"]["free_parameters"] == len(result.free_names)
    # The table row is the one rank prints for this fit, cell for cell but the columns
    # only refits or the Jacobian give.
    row = (out / "evaluation.csv").read_text().splitlines()[1].split(",")
    header = (out / "evaluation.csv").read_text().splitlines()[0].split(",")
    cells = dict(zip(header, row, strict=True))
    g, c = result.goodness[0], result.criteria
    assert cells["fit_percent"] == f"{g.fit_percent:.2f}"
    assert cells["aicc"] == f"{c.aicc:.2f}" and cells["bic"] == f"{c.bic:.2f}"
    assert cells["holdout_error"] == "-" and cells["identifiability"] == "-"


def test_fit_applied_to_other_data_counts_no_free_parameters(saved_fit):
    _, path = saved_fit
    e = evaluate("demo", [path], responses=RESPONSES)
    (row,) = e.rows
    assert row["free_parameters"] == 0 and "other data" in e.results[row["model"]].source


def _independent_numpy(model, values, frequency_hz, data):
    """Seat-to-head modulus by a dense complex solve, and the domain.md formulas."""
    theta = np.array([values[n] for n in model.parameter_names])
    m = theta[: model.dof]
    names = model.parameter_names
    M = np.diag(m)
    K = np.zeros((model.dof, model.dof))
    C = np.zeros_like(K)
    kb = np.zeros(model.dof)
    cb = np.zeros(model.dof)
    index = {s: i for i, s in enumerate(model.segments)}
    for link in model.links:
        k, c = values[link.stiffness_name], values[link.damping_name]
        j = index[link.upper]
        if link.lower == "seat":
            K[j, j] += k
            C[j, j] += c
            kb[j] += k
            cb[j] += c
        else:
            i = index[link.lower]
            for a, b, sign in ((i, i, 1), (j, j, 1), (i, j, -1), (j, i, -1)):
                K[a, b] += sign * k
                C[a, b] += sign * c
    assert len(names) == model.dof + 2 * len(model.links)
    w = 2 * np.pi * frequency_hz
    head = np.array([np.linalg.solve(K - wi**2 * M + 1j * wi * C, kb + 1j * wi * cb) for wi in w])[
        :, index["head"]
    ]
    yhat = np.abs(head)
    y = data
    error = np.linalg.norm(y - yhat)
    spread = np.linalg.norm(y - y.mean())
    rss = float(np.sum((y - yhat) ** 2))  # the ISO curve has no SD: weights 1
    n = y.size
    return {
        "fit_percent": 100 * (1 - error / spread),
        "r_squared": 1 - error**2 / spread**2,
        "rmse": math.sqrt(rss / n),
        "max_error": float(np.max(np.abs(y - yhat))),
        "aic": n * math.log(rss / n),  # k = 0: nothing was estimated from these data
        "bic": n * math.log(rss / n),
        "peak_frequency_model_hz": float(frequency_hz[np.argmax(yhat)]),
        "peak_value_model": float(yhat.max()),
    }


def test_4dof_preset_on_iso_equals_independent_numpy():
    model = models.load("4dof")
    data = datasets.load("iso5982_stht_mean")
    preset = model.presets["wan_schimmels_1995"].values
    expected = _independent_numpy(model, preset, data.frequency_hz, data.response("stht").modulus)
    e = evaluate(data, ["4dof:wan_schimmels_1995"])
    (row,) = e.rows
    assert row["free_parameters"] == 0 and row["aicc"] == row["aic"]
    for name, value in expected.items():
        # Two float64 computations of the same solve: agreement to ~1e-12 relative.
        assert row[name] == pytest.approx(value, rel=1e-10), name


def test_cli_writes_rank_tables_and_figure(tmp_path, capsys):
    out = tmp_path / "eval"
    code = main(
        [
            "evaluate",
            "iso5982_stht_mean",
            "2dof",
            "4dof",
            "4dof:wan_schimmels_1995",
            "--set",
            "m_head=5.0",
            "--out",
            str(out),
        ]
    )
    printed = capsys.readouterr().out
    assert code == 0 and "Given parameter sets (not fitted)" in printed
    for name in ("evaluation.csv", "evaluation.md", "evaluation.tex", "evaluation.json"):
        assert (out / name).stat().st_size > 0
    assert (out / "comparison.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / "comparison.svg").is_file()
    e = evaluate(
        "iso5982_stht_mean",
        ["2dof", "4dof", "4dof:wan_schimmels_1995"],
    )
    # Same columns as seatfit rank's ranking.csv.
    header = (out / "evaluation.csv").read_text().splitlines()[0]
    assert header == ranking_csv(e).splitlines()[0]
    assert header.startswith("rank,model,dof,free_parameters,fit_percent")
    # --set changed the head mass of every model that has one, and so the numbers.
    saved = json.loads((out / "evaluation.json").read_text())["parameter_sets"]
    assert all(s["values"]["m_head"] == 5.0 for s in saved.values())
    assert (
        saved["2dof (set)"]["goodness"][0]["fit_percent"]
        != e.results["2dof"].goodness[0].fit_percent
    )


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["4dof", "--set", "k_nothing=1"], "no MODEL given has a parameter 'k_nothing'"),
        (["4dof:no_such_preset"], "has no preset 'no_such_preset'"),
        (["4dof:no_such_preset"], "use one of: default, wan_schimmels_1995"),
        (["2dof:no_such_preset"], "'no_such_preset'; use default, its only parameter set"),
        ([], "nothing to evaluate"),
        (["4dof", "--values", "missing/fit.json"], "missing/fit.json"),
        (["4dof", "--criterion", "holdout"], "hold-out error needs refits"),
        (["4dof", "--response", "impedance"], "no 'impedance' curve"),
    ],
)
def test_bad_arguments_are_one_line(tmp_path, capsys, args, message):
    code = main(["evaluate", "iso5982_stht_mean", *args, "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert code == 2 and len(err.splitlines()) == 1 and message in err, err
    assert not (tmp_path / "o").exists()
