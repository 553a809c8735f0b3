"""Side-by-side benchmarks of seatfit against lmfit and SciPy on the same problems.

``python -m seatfit.benchmarks`` (or ``make bench``) runs the full suite; ``--quick``
runs every workload on the smallest cases (a check that the suite works, not a
measurement). The table is printed and the JSON written to ``benchmarks/results/``
(``--out`` elsewhere).
Workloads: ``_workloads.py`` and ``_step_profile.py``; the problem: ``_problems.py``;
the numpy response and the lmfit and SciPy drivers: ``_baselines.py``; timing and
memory: ``_measure.py``; table, slopes, targets and JSON: ``_report.py``.
"""

import os

# The baselines solve tiny batched systems (2x2 to 11x11) with numpy on OpenBLAS, whose
# threads cost more to wake than such a system takes to solve: they run with one
# thread, their best setting, which has to be set before numpy is first imported.
# seatfit's fits run in XLA, with its own thread pool; the cold-start child (seatfit
# rank) gets the user's setting.
BLAS_THREADS_SET = "OPENBLAS_NUM_THREADS" not in os.environ
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from seatfit.benchmarks._main import main, run  # noqa: E402
from seatfit.benchmarks._workloads import Settings  # noqa: E402

__all__ = ["Settings", "main", "run"]
