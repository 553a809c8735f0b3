"""Where a cohort's fits run: in this process, in local worker processes, or on a Dask
distributed cluster; results are handed back as each task finishes.

Every backend runs the same task function on the same pickled arguments, and the
fitting engine gives the same bits in any process (``_workers.py``), so the results
do not depend on where they ran.

- ``workers=1``: one after the other in this process.
- ``workers=N``: N spawned processes (``_workers.py``'s start-up: float64, the parent's
  compilation cache). A worker that dies (killed, out of memory) breaks the pool: the
  pool is started again and the unfinished tasks are resubmitted, each at most
  ``retries`` times.
- ``scheduler=ADDRESS``: a ``dask.distributed`` client of that scheduler (imported only
  here; install ``seatfit[cluster]``). The scheduler reschedules the tasks of a worker
  that dies (up to its ``distributed.scheduler.allowed-failures``, default 3), and a
  task that raises is retried ``retries`` times.

A task that raises a :class:`~seatfit.SeatfitError` has its error handed back as the
outcome (one task's bad input does not stop the others); any other exception stops
the run.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool

from seatfit._environment import SCHEDULER_ENV
from seatfit._errors import FitError, SeatfitError
from seatfit.fitting._workers import _cache_settings, _start_worker

#: How often a task is resubmitted after its worker died (local) or it raised (Dask).
RETRIES = 2
#: Seconds to wait for a Dask scheduler to answer.
CONNECT_TIMEOUT_S = 30


class Outcome:
    """What a task gave: ``value`` (its return value) or ``error`` (a SeatfitError)."""

    __slots__ = ("error", "value")

    def __init__(self, value=None, error: SeatfitError | None = None):
        self.value = value
        self.error = error


#: Whether this process took the compilation cache settings of a Dask client already.
_configured = False


def _guarded(fn: Callable, settings: dict | None, args: tuple) -> Outcome:
    global _configured
    if settings is not None and not _configured:
        _start_worker(settings)
        _configured = True
    try:
        return Outcome(fn(*args))
    except SeatfitError as exc:
        return Outcome(error=exc)


def run_tasks(
    fn: Callable,
    tasks: Sequence[tuple],
    *,
    workers: int = 1,
    scheduler: str | None = None,
    retries: int = RETRIES,
    keys: Sequence[str] | None = None,
) -> Iterator[tuple[int, Outcome]]:
    """``(index, Outcome of fn(*tasks[index]))`` for every task, in the order they finish.

    ``keys`` (Dask only) name the tasks on the cluster (default ``seatfit-<index>``).
    """
    if scheduler:
        yield from _run_dask(fn, tasks, scheduler, retries, keys)
    elif int(workers) <= 1 or len(tasks) <= 1:
        for i, task in enumerate(tasks):
            yield i, _guarded(fn, None, task)
    else:
        yield from _run_processes(fn, tasks, int(workers), retries)


def _run_processes(fn, tasks, workers: int, retries: int):
    settings = _cache_settings()
    pending = dict(enumerate(tasks))
    tries = dict.fromkeys(pending, 0)
    while pending:
        pool = ProcessPoolExecutor(
            max_workers=min(workers, len(pending)),
            mp_context=multiprocessing.get_context("spawn"),
            initializer=_start_worker,
            initargs=(settings,),
        )
        broken = False
        try:
            futures = {pool.submit(_guarded, fn, None, task): i for i, task in pending.items()}
            while futures and not broken:
                done, _ = wait(futures, return_when=FIRST_COMPLETED)
                for future in done:
                    i = futures.pop(future)
                    try:
                        outcome = future.result()
                    except BrokenProcessPool:
                        broken = True
                        continue
                    del pending[i]
                    yield i, outcome
        finally:
            pool.shutdown(wait=not broken, cancel_futures=True)
        if broken:
            for i in pending:
                tries[i] += 1
                if tries[i] > retries:
                    raise FitError(
                        f"a worker process died {tries[i]} times while fitting task {i}",
                        fix="check the memory available per worker; use fewer `workers`",
                    )


def _run_dask(fn, tasks, scheduler: str, retries: int, keys):
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise FitError(
            "scheduler needs dask.distributed, which is not installed",
            fix="pip install 'seatfit[cluster]'",
        ) from None
    try:
        client = Client(scheduler, timeout=CONNECT_TIMEOUT_S, set_as_default=False)
    except (OSError, TimeoutError, ValueError) as exc:
        raise FitError(
            f"cannot reach the Dask scheduler ({exc})",
            where=scheduler,
            fix=f"start one (dask scheduler) or correct `scheduler` / {SCHEDULER_ENV}",
        ) from None
    settings = _cache_settings()
    try:
        futures = {}
        for i, task in enumerate(tasks):
            key = keys[i] if keys is not None else f"seatfit-{i}"
            future = client.submit(
                _guarded, fn, settings, task, key=key, pure=False, retries=retries
            )
            futures[future] = i
        for future in as_completed(list(futures), loop=client.loop):
            try:
                outcome = future.result()
            except Exception as exc:  # e.g. KilledWorker: its workers died too often
                raise FitError(
                    f"task {future.key} failed on the cluster ({type(exc).__name__}: {exc})",
                    where=scheduler,
                    fix="see the scheduler's log; rerun the same command to resume",
                ) from None
            yield futures[future], outcome
    finally:
        client.close()
