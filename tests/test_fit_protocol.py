"""Fitting seatfit models to synthetic curves: recovery, intervals, identifiability."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from seatfit import datasets, models
from seatfit.fitting import FitResult, fit

FREQ = np.linspace(0.5, 20.0, 120)
NOISE = 0.02


def perturbed_truth(model, seed, spread=0.25, masses=False):
    """Default set with k and c (and masses if asked) moved log-normally."""
    rng = np.random.default_rng(seed)
    truth = model.default_parameters()
    return {
        n: v * float(np.exp(spread * rng.standard_normal()))
        if (masses or not n.startswith("m_"))
        else v
        for n, v in truth.items()
    }


@pytest.fixture(scope="module", params=models.available())
def recovery(request):
    model = models.load(request.param)
    truth = perturbed_truth(model, seed=11)
    data = datasets.synthesize(
        model, truth, FREQ, responses=("stht",), noise=NOISE, seed=3, name=f"rec_{model.name}"
    )
    # 4 rounds of 8 runs: the budget these checks were set for (the default was 4
    # rounds then, 12 now); more rounds could only lower the cost they compare.
    return model, truth, data, fit(model, data, starts=8, budget=32, seed=0)


def test_fit_at_least_as_good_as_truth(recovery):
    model, truth, data, result = recovery
    y = data.response("stht").modulus
    h_true = np.abs(model.response(truth, data.frequency_hz)[:, model.segment_index("head")])
    true_fit = 100 * (1 - np.linalg.norm(y - h_true) / np.linalg.norm(y - y.mean()))
    # The truth is one admissible point of the search, so the optimum can only be
    # better in the weighted cost; fit % is unweighted, so allow the difference the
    # weighting can make: a hair, far below the 2 % noise level.
    assert result.goodness_of("stht").fit_percent >= true_fit - 0.05
    assert result.criteria.chi_square <= _weighted_rss(data, h_true) * (1 + 1e-9)


def _weighted_rss(data, model_curve):
    r = data.response("stht")
    return float(np.sum(((model_curve - r.modulus) / r.std) ** 2))


def test_determined_parameters_cover_truth(recovery):
    model, truth, _, result = recovery
    determined = [e for e in result.estimates if e.vary and not e.flagged]
    if model.name == "2dof":
        # Four parameters from one resonance curve: the data do fix them (up to the
        # chain's two mirror optima, which the intervals include).
        assert len(determined) == 4, result.report()
    misses = [e.name for e in determined if not (e.lower95 <= truth[e.name] <= e.upper95)]
    # 95 % intervals: with up to ~20 determined parameters one miss is expected at
    # the 5 % level; two or more at once would be a 1-in-~6 event for 20 and
    # rarer for fewer, so allow at most one miss per model.
    assert len(misses) <= 1, misses


def test_masses_fixed_for_transmissibility_only(recovery):
    _, _, _, result = recovery
    assert all(not e.vary for e in result.estimates if e.name.startswith("m_"))


def test_interval_coverage_4dof():
    model = models.load("4dof")
    truth = perturbed_truth(model, seed=5)
    covered = total = 0
    for seed in range(50):
        data = datasets.synthesize(
            model, truth, FREQ, responses=("stht",), noise=NOISE, seed=100 + seed
        )
        result = fit(model, data, starts=1, start=truth)
        for e in result.estimates:
            if e.vary:
                total += 1
                covered += e.lower95 <= truth[e.name] <= e.upper95
    # 50 seeds x 8 parameters: binomial SD of the coverage at p = 0.95 is about 1 %,
    # so an honest 95 % interval lands in 85-99 % except by gross miscalibration.
    assert 0.85 <= covered / total <= 0.99, covered / total


def test_mass_scale_undetermined_without_apparent_mass():
    model = models.load("2dof")
    truth = model.default_parameters()
    data = datasets.synthesize(
        model, truth, FREQ, responses=("stht", "apparent_mass"), noise=NOISE, seed=1
    )
    only_tr = fit(model, data, responses=("stht",), free=["m_*"], starts=1)
    words = [d.description for d in only_tr.identifiability.undetermined]
    assert any("mass scale" in w for w in words), words
    with_am = fit(model, data, responses=("stht", "apparent_mass"), starts=1)
    assert all(e.vary for e in with_am.estimates)
    assert not any("mass scale" in d.description for d in with_am.identifiability.undetermined)
    assert with_am.identifiability.numerical_rank == len(with_am.free_names)


def test_multistart_reaches_fit_from_truth():
    data = datasets.load("synthetic_4dof")
    truth = data.metadata.truth["parameters"]
    from_truth = fit("4dof", data, starts=1, start=truth)
    multi = fit("4dof", data, starts=64, seed=0)
    assert multi.criteria.chi_square <= from_truth.criteria.chi_square * (1 + 1e-6)


@pytest.mark.parametrize("method", ["lmfit", "scipy"])
def test_methods_agree_with_lm(method):
    data = datasets.load("synthetic_2dof")
    lm = fit("2dof", data, starts=1, method="lm")
    other = fit("2dof", data, starts=1, method=method)
    # Same optimum of a well-posed 4-parameter problem: costs agree to the solvers'
    # stopping tolerances (1e-10 relative in cost), values to the square root of it.
    assert other.criteria.chi_square == pytest.approx(lm.criteria.chi_square, rel=1e-8)
    for name, value in lm.values.items():
        assert other.values[name] == pytest.approx(value, rel=1e-4), name


def test_cli_fit_writes_outputs_and_json_round_trips(tmp_path):
    out = tmp_path / "fit4"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "seatfit.cli",
            "fit",
            "synthetic_2dof",
            "2dof",
            "--starts",
            "4",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 0, proc.stderr
    assert "[[Parameters]]" in proc.stdout
    for name in ("fit.json", "parameters.csv", "fit.png"):
        assert (out / name).stat().st_size > 0, name
    # The command's fit is the library's: same protocol, same seed, same result.
    assert FitResult.load(out / "fit.json").values == fit("2dof", "synthetic_2dof", starts=4).values
    raw = json.loads((out / "fit.json").read_text())
    assert raw["schema"] == "seatfit.fit" and raw["seed"] == 0
    assert len(raw["dataset"]["sha256"]) == 64 and raw["versions"]["jax"]


def test_result_round_trips_in_memory(tmp_path):
    result = fit("2dof", datasets.load("synthetic_2dof"), starts=2)
    result.save(tmp_path / "fit.json")
    assert FitResult.load(tmp_path / "fit.json") == result
    # Every start's end point is kept; the best start's is the fitted set (up to the
    # clip back into the bounds, a rounding error of exp(log(bound))).
    table = result.multistart_dataframe()
    assert list(table.columns[-len(result.free_names) :]) == list(result.free_names)
    best = table.iloc[result.multistart.best_index]
    for name in result.free_names:
        assert best[name] == pytest.approx(result.values[name], rel=1e-12), name
    assert set(result.to_dataframe().index) == set(models.load("2dof").parameter_names)
    goodness = result.goodness_dataframe()
    assert list(goodness.index) == [g.response for g in result.goodness]
    assert goodness.loc["stht", "fit_percent"] == result.goodness_of("stht").fit_percent
    assert "<table>" in result._repr_html_()
    params = result.to_lmfit()
    assert params["k_seat_main_body"].value == result.values["k_seat_main_body"]
