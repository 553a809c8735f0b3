"""4. ``step_profile``: where one trial step of the LM engine spends its time.

The engine's lanes (``LMOptions().lanes`` starts side by side) make their trial steps
together. For the benchmark problem at ``fit_points`` frequencies, with the lanes at
the first starts of the design, this times three compiled calls, each vmapped over
the lanes and given the data as arguments, as in the engine:

- ``trial step``: one step of the engine's loop (all of one iteration);
- ``residual+jacobian``: the residual and exact Jacobian at the lanes' points (a step
  evaluates them once, at its trial point);
- ``decomposition``: the QR of ``[J D^-1 | r]`` and the SVD of its ``R``.

What the step does besides (trust-region radius, gain ratio, stopping tests, state
updates) is the difference. A sample is :data:`CALLS` back-to-back calls, so Python's
dispatch (tens of microseconds) is spread over them; the figures are per call.
"""

from __future__ import annotations

from collections.abc import Callable

import jax
import numpy as np

from seatfit import fitting
from seatfit.benchmarks._measure import Timing, measure
from seatfit.benchmarks._problems import bench_problem
from seatfit.fitting._levenberg_marquardt import _loop, _spectrum, residual_and_jacobian

#: Calls per timed sample.
CALLS = 50


def _calls(fn, args) -> Callable[[], object]:
    """``CALLS`` calls of ``fn(*args)``, blocking on the last."""

    def calls():
        out = None
        for _ in range(CALLS):
            out = fn(*args)
        return jax.block_until_ready(out)

    return calls


def step_profile(settings, model: str) -> list[dict]:
    problem = bench_problem(model, settings.fit_points)
    parameters = problem.parameters
    options = fitting.LMOptions()
    residual, layout = problem.problem.residual_function, parameters.layout
    lo, hi = parameters.internal_bounds()
    data = (parameters.base_values(), lo, hi, problem.problem.residual_args)
    lanes = options.lanes
    u0 = np.clip(problem.starts(max(lanes, 2))[:lanes], lo, hi)

    def lanes_of(piece):
        def run(x, base, lo, hi, args):
            return jax.vmap(getattr(_loop(residual, layout, options, base, lo, hi, args), piece))(x)

        return jax.jit(run)

    # One iteration evaluates the start points; the lanes then stand at a trial step.
    state = lanes_of("iterate")(lanes_of("init")(u0, *data), *data)
    both = jax.jit(
        jax.vmap(residual_and_jacobian(residual, layout, options.jacobian), in_axes=(0, None, None))
    )
    scaled = state.jac / state.scale[:, None, :]
    parts = {
        "trial step": (lanes_of("iterate"), (state, *data)),
        "residual+jacobian": (both, (state.u, data[0], data[3])),
        "decomposition": (jax.jit(jax.vmap(_spectrum)), (scaled, state.r)),
    }
    rows = []
    for method, (fn, args) in parts.items():
        timing, _ = measure(_calls(fn, args), repeats=settings.repeats_evaluation)
        per_call = Timing(
            tuple(s / CALLS for s in timing.samples_s), timing.peak_rss_mib, timing.rss_scope
        )
        rows.append(
            {
                "workload": "step_profile",
                "model": model,
                "method": method,
                **per_call.summary(),
                "lanes": lanes,
                "per_lane_s": per_call.median_s / lanes,
                "frequencies": settings.fit_points,
                "free_parameters": int(u0.shape[1]),
            }
        )
    return rows
