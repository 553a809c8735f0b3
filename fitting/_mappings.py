"""Keep a long-lived process clear of the kernel's limit on memory mappings.

XLA's CPU backend maps about twenty memory regions for each compiled executable, and
JAX keeps every executable of a live function. Every model, curve set and frequency
grid is a shape of its own, so a process that fits many datasets (a notebook, a cohort
worker, a ranking of many folders) accumulates executables, and Linux refuses a
process more than ``vm.max_map_count`` mappings (65530 by default): the next
compilation then dies inside XLA, with a segfault and no Python error.

:func:`release_if_crowded` runs before each fit: when the process holds more than
:data:`CROWDED` of the limit it drops JAX's compiled code (``jax.clear_caches()``),
and the fits that follow compile what they need again. Results do not change: the
same programs are recompiled. Where ``/proc`` does not exist (not Linux) it does
nothing.
"""

from __future__ import annotations

from pathlib import Path

import jax

#: The share of ``vm.max_map_count`` above which compiled code is released: half
#: leaves room for the fits of one ranking (a few thousand mappings) before the check
#: runs again.
CROWDED = 0.5
MAPS = Path("/proc/self/maps")
LIMIT = Path("/proc/sys/vm/max_map_count")


def mapping_count(maps: Path = MAPS) -> int | None:
    """Memory mappings this process holds (lines of ``/proc/self/maps``), or None."""
    try:
        return maps.read_bytes().count(b"\n")
    except OSError:
        return None


def mapping_limit(limit: Path = LIMIT) -> int | None:
    """The kernel's limit on mappings per process, or None where it cannot be read."""
    try:
        return int(limit.read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None


def release_if_crowded(maps: Path = MAPS, limit: Path = LIMIT) -> bool:
    """Drop JAX's compiled code when the process holds more than :data:`CROWDED` of
    its mapping limit; returns whether it did."""
    count, most = mapping_count(maps), mapping_limit(limit)
    if count is None or most is None or count <= CROWDED * most:
        return False
    jax.clear_caches()
    return True
