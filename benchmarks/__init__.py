"""Side-by-side benchmarks of seatfit against lmfit and SciPy on the same problems.

``python -m seatfit.benchmarks`` (or ``make bench``) runs the full suite;
``--quick`` runs every workload on the smallest cases (under 2 minutes). The table is
printed and the JSON written to ``benchmarks/results/`` (``--out`` elsewhere).
Workloads: ``_workloads.py`` and ``_step_profile.py``; the problem: ``_problems.py``;
the numpy response and the lmfit and SciPy drivers: ``_baselines.py``; timing and
memory: ``_measure.py``; table, slopes, targets and JSON: ``_report.py``.
"""

import os

# The baselines solve tiny batched systems with numpy on OpenBLAS, whose threads only
# slow those down here (measured on this 2-core machine: 7x7 and 11x11 batches 2-3 x
# slower with the default threads than with one). They get their best setting; it has
# to be set before numpy is first imported. seatfit's fits run in XLA, with its own
# thread pool; the cold-start child (seatfit rank) gets the user's setting.
BLAS_THREADS_SET = "OPENBLAS_NUM_THREADS" not in os.environ
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from seatfit.benchmarks._main import main, run  # noqa: E402
from seatfit.benchmarks._workloads import Settings  # noqa: E402

__all__ = ["Settings", "main", "run"]
