"""Fits started from several threads at once finish, with the results of one thread.

Two engine runs executing at once in one process hang in XLA's CPU runtime (seen with
jax 0.10.2); ``minimize`` runs the engine one call at a time. Without that lock this
test does not finish: the join times out and the assertion fails.
"""

from __future__ import annotations

import threading

import numpy as np

from seatfit.benchmarks._problems import bench_problem
from seatfit.fitting import minimize


def test_fits_from_two_threads_finish_with_the_sequential_results():
    runs = []
    for name in ("2dof", "4dof"):
        bench = bench_problem(name)
        problem = bench.problem
        starts = problem.parameters.free_physical(bench.starts(64))
        runs.append((problem, starts))

    def fit(problem, starts):
        return minimize(
            problem.residual_function,
            problem.parameters,
            starts=starts,
            args=problem.residual_args,
        )

    sequential = [fit(*run) for run in runs]  # compiles both
    results = [None, None]

    def work(i):
        results[i] = fit(*runs[i])

    threads = [threading.Thread(target=work, args=(i,), daemon=True) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        # These fits take about a second each here; a minute means a hang.
        t.join(timeout=60)
    assert not any(t.is_alive() for t in threads), "a fit from a thread did not finish"
    for threaded, alone in zip(results, sequential, strict=True):
        np.testing.assert_array_equal(threaded.runs.final, alone.runs.final)
        np.testing.assert_array_equal(threaded.runs.cost, alone.runs.cost)
