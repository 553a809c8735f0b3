"""Process facts and environment variables that the command line reads when it builds
its options, kept apart from the engine so that a command starts without importing
JAX."""

from __future__ import annotations

import os

#: Environment variable naming the Dask scheduler of ``seatfit cohort`` when
#: ``--scheduler`` is not given.
SCHEDULER_ENV = "SEATFIT_SCHEDULER"


def default_workers() -> int:
    """One worker per CPU core this process may run on."""
    if hasattr(os, "sched_getaffinity"):  # respects CPU sets of containers; not macOS
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1
