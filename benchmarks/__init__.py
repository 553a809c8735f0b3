"""Side-by-side benchmarks of seatfit against lmfit and SciPy on the same problems.

``python -m seatfit.benchmarks`` (or ``make bench``) runs the full suite;
``--quick`` runs every workload on the smallest cases (under 2 minutes). The table is
printed and the JSON written to ``benchmarks/results/`` (``--out`` elsewhere).
Workloads: ``_workloads.py``; the problem: ``_problems.py``; the numpy response and
the lmfit and SciPy drivers: ``_baselines.py``; timing and memory: ``_measure.py``;
table, slopes, targets and JSON: ``_report.py``.
"""

from seatfit.benchmarks._main import main, run
from seatfit.benchmarks._workloads import Settings

__all__ = ["Settings", "main", "run"]
