"""Independent fits in worker processes, one task per process at a time.

The fitting engine runs on one core (its loop of small operations gains nothing from
XLA's intra-op threads), so fits of different models run side by side in separate
processes. Not threads: concurrent executions of the engine in one process hang in
XLA's CPU runtime (seen with jax 0.10.2, two threads, two different models), so
``minimize`` runs one at a time per process (``tests/test_engine_threads.py``).

Workers are spawned (a fresh interpreter, nothing inherited from a parent that has
already started JAX's threads), take the parent's persistent compilation cache
settings, and return their results by pickling. With spawn, a script that calls this
must guard its top level with ``if __name__ == "__main__":``.
"""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor

#: JAX options a worker copies from its parent (the persistent compilation cache).
_CACHE_OPTIONS = (
    "jax_compilation_cache_dir",
    "jax_persistent_cache_min_compile_time_secs",
    "jax_persistent_cache_min_entry_size_bytes",
)


def _cache_settings() -> dict:
    import jax

    return {name: getattr(jax.config, name) for name in _CACHE_OPTIONS}


def _start_worker(settings: dict) -> None:
    import jax

    import seatfit  # noqa: F401  (float64 before any array exists)

    for name, value in settings.items():
        jax.config.update(name, value)


def map_in_processes(fn: Callable, tasks: Sequence[tuple], workers: int) -> list:
    """``[fn(*task) for task in tasks]``, on ``min(workers, len(tasks))`` processes.

    Tasks are handed out in the order given (put the longest first); results come
    back in that order. An exception raised by a task is raised here. With one
    worker or one task everything runs in this process.
    """
    count = min(int(workers), len(tasks))
    if count <= 1:
        return [fn(*task) for task in tasks]
    with ProcessPoolExecutor(
        max_workers=count,
        mp_context=multiprocessing.get_context("spawn"),
        initializer=_start_worker,
        initargs=(_cache_settings(),),
    ) as pool:
        futures = [pool.submit(fn, *task) for task in tasks]
        return [f.result() for f in futures]
