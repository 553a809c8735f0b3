"""``rank(holdout_bands=0)``: no hold-out error and none of its refits; the fits and
every other column are those of the same ranking with hold-out bands."""

from __future__ import annotations

import re

import numpy as np
import pytest

from seatfit import FitError
from seatfit.fitting import _rank, rank
from seatfit.reports import ranking_text, write_ranking
from seatfit.reports._tables import ranking_caption
from seatfit.results import Ranking

SMALL = dict(models=("2dof", "4dof"), starts=2, budget=2, seed=0)


def test_no_bands_skip_the_refits_and_change_nothing_else(tmp_path, monkeypatch):
    calls = []
    real = _rank.holdout_error
    monkeypatch.setattr(_rank, "holdout_error", lambda *a: calls.append(a[1]) or real(*a))
    with_bands = rank("synthetic_4dof", holdout_bands=2, **SMALL)
    assert calls == [2, 2]  # one hold-out error per model
    calls.clear()
    without = rank("synthetic_4dof", holdout_bands=0, **SMALL)
    assert calls == []
    for a, b in zip(with_bands.rows, without.rows, strict=True):
        assert a["holdout_error"] > 0 and b["holdout_error"] is None
        assert {k: v for k, v in b.items() if k != "holdout_error"} == {
            k: v for k, v in a.items() if k != "holdout_error"
        }
    assert "no hold-out error" in ranking_caption(without)
    assert "nan" not in ranking_text(without).lower()
    # Every file of the folder, figures and HTML report included, renders it.
    report = write_ranking(without, tmp_path)
    assert "no hold-out error" in report.read_text()
    assert Ranking.load(tmp_path).rows == without.rows


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (dict(holdout_bands=1), "holdout_bands must be 0 (no hold-out error) or at least 2"),
        (dict(holdout_bands=-2), "holdout_bands must be 0"),
        (dict(holdout_bands=0, criterion="holdout"), "needs a hold-out error"),
    ],
)
def test_bad_bands_are_refused_before_fitting(options, message):
    with pytest.raises(FitError, match=re.escape(message)):
        rank("synthetic_4dof", **{**SMALL, **options})


def test_the_refits_polish_only_their_swap_rounds_lowest_end_points(monkeypatch):
    # The full fit polishes every swap run of its straight swap rounds (from the swapped
    # points); a hold-out refit runs its swaps by LM only and polishes at most one
    # polish call's lanes per swap round (min(4, starts)), among all its end points, as
    # in its design round.
    fits, real = [], _rank.fit_problem

    def kept(*args, **kwargs):
        fits.append(real(*args, **kwargs))
        return fits[-1]

    monkeypatch.setattr(_rank, "fit_problem", kept)
    rank("synthetic_4dof", holdout_bands=2, **{**SMALL, "models": ("4dof",)})
    full, *refits = (f.multistart for f in fits)
    assert len(refits) == 2

    def swap_rounds(m):
        swap = np.array([o == "swap" for o in m.origin])
        return [swap & (m.round == r) for r in np.unique(m.round[swap])]

    lanes = min(4, SMALL["starts"])
    for m in refits:
        assert all(np.sum(m.polished[s]) <= lanes for s in swap_rounds(m))
    assert swap_rounds(full) and all(np.all(full.polished[s]) for s in swap_rounds(full)[0::2])
    # The rule differs here: some refit leaves a swap run within 1.5x of its best.
    assert any(
        np.any(~m.polished[s] & (m.cost[s] <= 1.5 * m.cost.min()))
        for m in refits
        for s in swap_rounds(m)
    )
