"""Does the ranking find the model that made the data, where the data can tell? (b)

(b) The bundled seat-to-head-only curves: the generating model must reach a fit % at
least as high as every smaller model. The AICc ranks are recorded in
``tests/artifacts/rank_bundled.json`` (``rank_artifacts.py``), not asserted; the
rankings have no hold-out error (what is asserted needs none, and its refits would
quadruple the fits).
(a), every segment observed, is ``test_rank_recovery.py``.
"""

from __future__ import annotations

import pytest
from rank_artifacts import STARTS, record

from seatfit import models
from seatfit.fitting import rank

MODELS = models.available()


@pytest.fixture(scope="module")
def bundled():
    rankings = {
        name: rank(f"synthetic_{name}", starts=STARTS, budget=STARTS, seed=0, holdout_bands=0)
        for name in MODELS
    }
    record("rank_bundled.json", {f"synthetic_{n}": r for n, r in rankings.items()})
    return rankings


@pytest.mark.parametrize(
    "truth", [n for n in MODELS if models.load(n).dof > min(models.load(m).dof for m in MODELS)]
)
def test_generating_model_fits_at_least_as_well_as_smaller_ones(bundled, truth):
    rows = {r["model"]: r for r in bundled[truth].rows}
    smaller = [n for n in MODELS if models.load(n).dof < models.load(truth).dof]
    for name in smaller:
        assert rows[truth]["fit_percent"] >= rows[name]["fit_percent"], (
            truth,
            {n: rows[n]["fit_percent"] for n in rows},
        )
