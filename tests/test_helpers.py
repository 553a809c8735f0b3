"""Helper processes sharing a search round's runs (``fitting/_helpers.py``).

A start's result depends on the engine's lanes only, so a round split into chunks of at
least a lane-full each, some run in a spawned helper, must give every start's end point,
cost, iterations and status bit for bit as the round run here in one call.
"""

from __future__ import annotations

import numpy as np
import pytest

from seatfit import datasets, models
from seatfit._errors import FitError
from seatfit.fitting import _helpers, fit
from seatfit.fitting._fit import SEARCH_OPTIONS
from seatfit.fitting._helpers import Helpers, chunk_rows, helpers_for
from seatfit.fitting._minimize import Ends
from seatfit.fitting._problem import build_problem
from seatfit.fitting._search import _run_padded, start_design


@pytest.fixture(scope="module")
def problem():
    return build_problem(models.load("4dof"), datasets.load("demo"))


def _round(problem, count, helpers=None, rows=32):
    params = problem.parameters
    lo, hi = params.internal_bounds()
    u0 = np.clip(params.to_internal(start_design(problem, count, seed=3)), lo, hi)
    return _run_padded(
        "lm",
        problem.residual_function,
        params,
        u0,
        lo,
        hi,
        SEARCH_OPTIONS,
        problem.residual_args,
        0,
        rows,
        helpers,
    )


def test_a_round_shared_with_a_helper_ends_the_same_bit_for_bit(problem):
    alone = {count: _round(problem, count) for count in (32, 40)}
    lanes = SEARCH_OPTIONS.lanes
    with Helpers(problem, "lm", SEARCH_OPTIONS, 0, workers=2, rows=lanes) as helpers:
        helpers.wait()
        # 32 starts in chunks of a lane-full: 0 and 2 here, 1 and 3 in the helper; 40
        # starts (a first round with extra starts): a fifth chunk here.
        shared = {count: _round(problem, count, helpers) for count in (32, 40)}
        helped = helpers.chunks_helped
    assert helped == 4
    for count in (32, 40):
        for field in Ends._fields:
            a, b = getattr(alone[count], field), getattr(shared[count], field)
            assert a.shape == b.shape and a.shape[0] == count, field
            assert np.array_equal(a, b, equal_nan=True), field


def test_rounds_run_here_until_the_helpers_are_ready():
    small = build_problem(models.load("2dof"), datasets.load("demo"))
    with Helpers(small, "lm", SEARCH_OPTIONS, 0, workers=2, rows=16) as helpers:
        ready = helpers.ready()
        # A helper spawns a fresh interpreter and compiles the engine: far more than
        # the microseconds between its start and this call.
        assert not ready
        out = helpers.run(lambda chunk: len(chunk), [np.zeros((16, 2))] * 3)
        assert out == [16, 16, 16] and helpers.chunks_helped == 0


@pytest.mark.parametrize(
    ("rows", "lanes", "workers", "chunk"),
    [(64, 8, 2, 32), (64, 8, 3, 22), (64, 8, 16, 8), (64, 8, 9, 8), (12, 8, 2, 12), (8, 8, 4, 8)],
)
def test_chunks_fill_the_lanes(rows, lanes, workers, chunk):
    assert chunk_rows(rows, lanes, workers) == chunk


@pytest.mark.parametrize(
    ("method", "workers", "rows"),
    [("lm", 1, 64), ("lmfit", 2, 64), ("scipy", 2, 64), ("lm", 2, 15)],
)
def test_no_helpers_where_they_could_not_keep_every_result(problem, method, workers, rows):
    with helpers_for(problem, method, SEARCH_OPTIONS, 0, workers, rows) as helpers:
        assert helpers is None


def test_a_fit_with_two_workers_is_the_fit_with_one():
    kwargs = dict(starts=16, budget=48, seed=1)
    one = fit("4dof", "synthetic_4dof", workers=1, **kwargs)
    two = fit("4dof", "synthetic_4dof", workers=2, **kwargs)
    a, b = one.multistart, two.multistart
    assert a.origin == b.origin
    for field in ("cost", "final", "iterations", "status", "root", "polished"):
        assert np.array_equal(getattr(a, field), getattr(b, field), equal_nan=True), field
    assert one.values == two.values


@pytest.mark.parametrize("workers", [0, -2, True])
def test_workers_below_one_are_refused(workers):
    with pytest.raises(FitError, match="workers must be at least 1"):
        fit("2dof", "synthetic_2dof", starts=4, budget=4, workers=workers)


def test_a_helper_that_cannot_start_fails_its_tasks_instead_of_restarting(monkeypatch):
    # What a helper process runs, here: a set-up failure (an object without the
    # problem's attributes) is kept, and every task raises it.
    monkeypatch.setattr(_helpers, "_HELD", {})
    _helpers._start_helper({}, object(), "lm", SEARCH_OPTIONS, 0)
    with pytest.raises(RuntimeError, match="could not start") as failed:
        _helpers._run_held(np.zeros((8, 2)))
    assert isinstance(failed.value.__cause__, AttributeError)
