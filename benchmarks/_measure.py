"""Wall time and peak memory of a callable, repeated: median, spread and peak RSS.

This machine is shared, so a single run says little: every figure is the median of
``repeats`` calls after ``warmup`` calls that are not counted (compilation, caches),
with the spread (min, max, interquartile range) beside it.

Peak memory is the resident set size high-water mark of this process (``VmHWM`` in
``/proc/self/status``), reset before each measurement by writing ``5`` to
``/proc/self/clear_refs`` (Linux >= 4.0). Where that is not possible the figure is the
process-lifetime peak from ``resource.getrusage``, and ``rss_scope`` says so.
"""

from __future__ import annotations

import resource
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

_STATUS = Path("/proc/self/status")
_CLEAR_REFS = Path("/proc/self/clear_refs")


@dataclass(frozen=True)
class Timing:
    """Wall times in seconds of ``repeats`` calls, and the peak RSS in MiB during them."""

    samples_s: tuple[float, ...]
    peak_rss_mib: float
    rss_scope: str  # "measurement" (reset before it) or "process" (lifetime peak)

    @property
    def repeats(self) -> int:
        return len(self.samples_s)

    @property
    def median_s(self) -> float:
        return float(np.median(self.samples_s))

    @property
    def min_s(self) -> float:
        return float(np.min(self.samples_s))

    @property
    def max_s(self) -> float:
        return float(np.max(self.samples_s))

    @property
    def iqr_s(self) -> float:
        """Interquartile range of the samples (0 for fewer than 2)."""
        q25, q75 = np.percentile(self.samples_s, [25, 75])
        return float(q75 - q25)

    def summary(self) -> dict:
        return {
            "median_s": self.median_s,
            "min_s": self.min_s,
            "max_s": self.max_s,
            "iqr_s": self.iqr_s,
            "repeats": self.repeats,
            "peak_rss_mib": self.peak_rss_mib,
            "rss_scope": self.rss_scope,
        }


def _reset_peak_rss() -> bool:
    try:
        _CLEAR_REFS.write_text("5")
        return True
    except OSError:
        return False


def _peak_rss_mib() -> float:
    try:
        for line in _STATUS.read_text().splitlines():
            if line.startswith("VmHWM:"):
                return int(line.split()[1]) / 1024.0  # kB
    except OSError:
        pass
    # ru_maxrss is in kB on Linux, bytes on macOS.
    scale = 1.0 if sys.platform == "darwin" else 1024.0
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * scale / 2**20


def measure(fn: Callable[[], object], *, repeats: int, warmup: int = 1) -> tuple[Timing, object]:
    """Call ``fn`` ``warmup`` times uncounted, then ``repeats`` times timed.

    ``fn`` must block until its result is ready (call ``jax.block_until_ready`` in it).
    Returns the timing and the result of the last call.
    """
    result = None
    for _ in range(warmup):
        result = fn()
    scope = "measurement" if _reset_peak_rss() else "process"
    samples = []
    for _ in range(repeats):
        start = time.perf_counter()
        result = fn()
        samples.append(time.perf_counter() - start)
    return Timing(tuple(samples), _peak_rss_mib(), scope), result


@dataclass(frozen=True)
class ProcessRun:
    """One child process: wall time (s), the peak RSS of it and its children (MiB), exit
    status and stderr tail."""

    wall_s: float
    peak_rss_mib: float
    returncode: int
    stderr_tail: str


def _status_kib(pid: int, field: str) -> int:
    """``field`` (``VmRSS``, ``VmHWM``) of process ``pid`` in kB; 0 if it is gone."""
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith(field + ":"):
                return int(line.split()[1])
    except (OSError, ValueError):
        pass
    return 0


def _descendants(pid: int) -> list[int]:
    """``pid`` and every process below it (from the parent ids in ``/proc/*/stat``)."""
    children: dict[int, list[int]] = {}
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            # The name (field 2) is in parentheses and may hold spaces: split after it.
            ppid = int(stat.read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        children.setdefault(ppid, []).append(int(stat.parent.name))
    tree, pending = [], [pid]
    while pending:
        tree.append(pending.pop())
        pending.extend(children.get(tree[-1], []))
    return tree


def run_process(argv: list[str], *, env: dict[str, str], cwd: str | Path) -> ProcessRun:
    """Run ``argv`` as a fresh process; wall time and the peak RSS of its process tree.

    Every 20 ms until it exits, the resident sizes (``VmRSS``) of the child and of
    every process below it (``seatfit rank --workers``) are summed; the peak is the
    largest sum, or the child's own ``VmHWM`` if that is larger (a peak of the child
    between two polls). Not ``ru_maxrss``: Linux carries the parent's high-water mark
    across ``fork`` and ``exec`` into it, so for a child of a large process it reports
    the parent's size.
    """
    start = time.perf_counter()
    with tempfile.TemporaryFile() as err:
        proc = subprocess.Popen(argv, env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=err)
        peak_kib = 0
        while proc.poll() is None:
            tree = sum(_status_kib(pid, "VmRSS") for pid in _descendants(proc.pid))
            peak_kib = max(peak_kib, tree, _status_kib(proc.pid, "VmHWM"))
            time.sleep(0.02)
        wall = time.perf_counter() - start
        err.seek(0)
        tail = err.read().decode(errors="replace")[-2000:]
    return ProcessRun(
        wall_s=wall, peak_rss_mib=peak_kib / 1024.0, returncode=proc.returncode, stderr_tail=tail
    )
