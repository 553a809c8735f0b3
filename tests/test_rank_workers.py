"""``rank(workers=N)``: models fitted in spawned processes give the same ranking."""

from __future__ import annotations

import numpy as np
import pytest

from seatfit import FitError
from seatfit.fitting import rank

SMALL = dict(models=("2dof", "4dof"), starts=4, seed=3, holdout_bands=2)


def test_two_workers_give_the_same_ranking_as_one_process():
    # Each worker compiles and runs the same code on the same inputs as this process,
    # so the results are the same bit for bit, not just to rounding.
    here = rank("synthetic_4dof", **SMALL)
    there = rank("synthetic_4dof", workers=2, **SMALL)
    assert list(there.results) == ["2dof", "4dof"]  # the order asked for, not the schedule
    assert there.rows == here.rows
    for name, result in here.results.items():
        other = there.results[name]
        np.testing.assert_array_equal(other.multistart.cost, result.multistart.cost)
        np.testing.assert_array_equal(other.multistart.final, result.multistart.final)
        assert other.values == result.values
    assert there.dataset == here.dataset


def test_workers_must_be_positive():
    with pytest.raises(FitError, match="workers must be at least 1, got 0"):
        rank("synthetic_4dof", workers=0, **SMALL)
