"""Helper processes that share a search round's runs with the process that searches.

The engine runs on one core (``_workers.py``), and a round's runs are independent, so
with ``workers`` processes a round's starts go through the engine in ``workers``
chunks at once: this process runs the first, spawned helpers holding the same problem
the others. A start's result depends on the engine's lanes only, not on which starts
share its call (``_lm_lanes.py``), so the split changes no result, bit for bit,
provided that every chunk fills the lanes: a round is split only into chunks of at
least ``options.lanes`` starts (:func:`chunk_rows`), and only for the compiled
methods (``lm``, ``secant``).

A helper compiles the engine for its chunk's shape the first time it runs one, which
takes seconds; it is given a chunk of NaN starts (which stop before their first step)
to compile on as soon as it starts, and rounds run in this process alone until every
helper has done so. Which process ran a chunk never changes a result, so a fit that
ends before its helpers are ready is simply the fit without them. Helpers are spawned
(a fresh interpreter with the parent's compilation-cache settings, as in
``_workers.py``) and stopped when the search ends, whether they are ready or not.
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing

import numpy as np

from seatfit._errors import FitError
from seatfit.fitting._minimize import Ends, run_method
from seatfit.fitting._workers import _cache_settings, _start_worker

#: Methods whose runs are split: the compiled engines, whose lanes make a start's
#: result independent of its chunk.
SPLIT_METHODS = ("lm", "secant")

#: What a helper holds: the problem's residual, parameters, bounds and arguments, and
#: the method, options and seed of the search.
_HELD: dict = {}


def check_workers(workers: int) -> int:
    """``workers`` as an int; fewer than 1 is a user mistake (FitError)."""
    if isinstance(workers, bool) or int(workers) < 1:
        raise FitError(f"workers must be at least 1, got {workers}")
    return int(workers)


def chunk_rows(rows: int, lanes: int, workers: int) -> int:
    """Starts per engine call when a round of ``rows`` starts is shared by ``workers``
    processes: ``rows`` split as evenly as the lanes allow, no chunk smaller than
    ``lanes`` (``rows`` itself when it cannot be split)."""
    parts = max(1, min(int(workers), int(rows) // int(lanes)))
    return math.ceil(int(rows) / parts)


def _start_helper(settings: dict, problem, method: str, options, seed: int) -> None:
    """A helper's set-up. A failure is kept for :func:`_run_held` to raise: raised here,
    it would only make the pool start the helper again, and again."""
    try:
        _start_worker(settings)
        params = problem.parameters
        _HELD.update(
            residual=problem.residual_function,
            params=params,
            bounds=params.internal_bounds(),
            args=problem.residual_args,
            method=method,
            options=options,
            seed=seed,
        )
    except Exception as error:  # noqa: BLE001  (re-raised by every task)
        _HELD["failure"] = error


def _run_held(chunk: np.ndarray) -> Ends:
    """One chunk (rows, n_free internal) through the held problem's method."""
    if "failure" in _HELD:
        raise RuntimeError("a helper process could not start") from _HELD["failure"]
    lo, hi = _HELD["bounds"]
    ends = run_method(
        _HELD["method"],
        _HELD["residual"],
        _HELD["params"],
        chunk,
        lo,
        hi,
        _HELD["options"],
        _HELD["args"],
        _HELD["seed"],
    )[0]
    return Ends(*(np.asarray(a) for a in ends))


class Helpers:
    """``workers - 1`` helper processes for one search (a context manager: the
    processes are stopped when it ends, compiling or not). ``rows``: starts per engine
    call (:func:`chunk_rows`); ``chunks_helped``: chunks the helpers have run."""

    def __init__(self, problem, method: str, options, seed: int, workers: int, rows: int):
        self.rows = rows
        self.chunks_helped = 0
        self._processes = workers
        self._pool = multiprocessing.get_context("spawn").Pool(
            workers - 1,
            initializer=_start_helper,
            initargs=(_cache_settings(), problem, method, options, seed),
        )
        blank = np.full((rows, problem.parameters.n_free), np.nan)
        self._warming = [self._pool.apply_async(_run_held, (blank,)) for _ in range(workers - 1)]

    def __enter__(self) -> Helpers:
        return self

    def __exit__(self, *exc) -> None:
        self._pool.terminate()
        self._pool.join()

    def ready(self) -> bool:
        """Whether every helper has compiled its engine (a failure to is raised here)."""
        if not all(r.ready() for r in self._warming):
            return False
        for r in self._warming:
            r.get()
        return True

    def wait(self) -> None:
        """Block until every helper is ready."""
        for r in self._warming:
            r.get()

    def run(self, local, chunks: list[np.ndarray]) -> list[Ends]:
        """``[local(c) for c in chunks]``, every ``workers``-th chunk here (from the
        first) and the others in the helpers once they are ready; in chunk order."""
        if not self.ready():
            return [local(c) for c in chunks]
        sent = {
            i: self._pool.apply_async(_run_held, (c,))
            for i, c in enumerate(chunks)
            if i % self._processes
        }
        here = {i: local(c) for i, c in enumerate(chunks) if not i % self._processes}
        self.chunks_helped += len(sent)
        return [here[i] if i in here else sent[i].get() for i in range(len(chunks))]


def helpers_for(problem, method: str, options, seed: int, workers: int, rows: int):
    """A context of :class:`Helpers` for a search of ``rows`` starts per round, or of
    None where ``workers`` is 1 or a split cannot keep every result (a method other
    than :data:`SPLIT_METHODS`, or rounds too small to fill the lanes of two chunks)."""
    workers = check_workers(workers)
    if workers == 1 or method not in SPLIT_METHODS or rows < 2 * options.lanes:
        return contextlib.nullcontext()
    chunk = chunk_rows(rows, options.lanes, workers)
    return Helpers(problem, method, options, seed, min(workers, math.ceil(rows / chunk)), chunk)
