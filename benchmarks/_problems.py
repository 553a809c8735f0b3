"""The benchmark problem: one model's seat-to-head modulus, fitted in log k and log c.

For a model order (``2dof`` ... ``11dof``): a synthetic seat-to-head curve at ``points``
frequencies, 0.5-20 Hz, from the default 60 kg set with every k and c moved by a seeded
log-normal factor (SD 0.25 in ln) and 2 % log-normal noise (``datasets.synthesize``).
The fitting problem is seatfit's default protocol for it (``fitting.build_problem``):
weights ``1 / std``, masses fixed, every k and c free in ln-space within a factor 30 of
the default set. Starts: the default set, then the protocol's scrambled Sobol design
over that box (``fitting.sobol_starts``), as ``fitting.fit`` uses them.

seatfit and both baselines get exactly these arrays.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

from seatfit import datasets, fitting, models

#: Relative noise of the synthetic curve and the SD (in ln) of the truth's perturbation.
NOISE = 0.02
TRUTH_SPREAD = 0.25
FMIN_HZ, FMAX_HZ = 0.5, 20.0


@dataclass(frozen=True, eq=False)
class BenchProblem:
    """Data, parameter layout, box and start design of one benchmark fit.

    ``base`` (P,) physical values (SI) of all parameters in ``model.parameter_names``
    order; ``free_index`` (n,) positions of the free ones (every k and c); ``lower``,
    ``upper``, ``start`` (n,) internal coordinates ``u = ln(value)``. ``problem`` is
    the same fit as seatfit's :class:`~seatfit.fitting.Problem`.
    """

    model: models.Model
    problem: fitting.Problem
    frequency_hz: np.ndarray  # (F,) Hz
    data: np.ndarray  # (F,) seat-to-head modulus
    weight: np.ndarray  # (F,) 1 / std
    segment_index: int
    base: np.ndarray
    free_index: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    start: np.ndarray
    seed: int

    @property
    def parameters(self) -> fitting.Parameters:
        return self.problem.parameters

    def starts(self, count: int) -> np.ndarray:
        """(count, n) internal start points: the default set, then the Sobol design."""
        if count == 1:
            return self.start[None]
        design = fitting.sobol_starts(self.parameters, count - 1, self.seed)
        return np.vstack([self.start, self.parameters.to_internal(design)])


@cache
def bench_problem(model_name: str, points: int = 200, seed: int = 0) -> BenchProblem:
    """The benchmark problem of ``model_name`` at ``points`` frequencies (cached)."""
    model = models.load(model_name)
    rng = np.random.default_rng(seed)
    truth = {
        name: value * float(np.exp(TRUTH_SPREAD * rng.standard_normal()))
        if not name.startswith("m_")
        else value
        for name, value in model.default_parameters().items()
    }
    dataset = datasets.synthesize(
        model,
        truth,
        np.linspace(FMIN_HZ, FMAX_HZ, points),
        responses=("stht",),
        noise=NOISE,
        seed=seed + 1,
        name=f"bench_{model_name}_{points}",
    )
    return bench_from(fitting.build_problem(model, dataset, responses=("stht",)), seed)


def bench_from(problem: fitting.Problem, seed: int = 0) -> BenchProblem:
    """The :class:`BenchProblem` of a seat-to-head fit built by ``fitting.build_problem``
    (any dataset), its Sobol design seeded with ``seed``."""
    targets = [(t.key, t.quantity) for t in problem.targets]
    if targets != [("stht", "modulus")] or problem.prior_sd is not None:
        raise RuntimeError("the numpy baseline fits the seat-to-head modulus alone, no prior")
    model = problem.model
    frequency_hz, data, weight, *_ = problem.residual_args
    parameters = problem.parameters
    lower, upper = parameters.internal_bounds()
    if not all(parameters.layout.log_free) or parameters.layout.ties:
        raise RuntimeError("the numpy baseline expects free log-parameters and no ties")
    return BenchProblem(
        model=model,
        problem=problem,
        frequency_hz=np.asarray(frequency_hz, dtype=np.float64),
        data=np.asarray(data, dtype=np.float64),
        weight=np.asarray(weight, dtype=np.float64),
        segment_index=model.segment_index("head"),
        base=parameters.base_values(),
        free_index=np.asarray(parameters.layout.free_index),
        lower=lower,
        upper=upper,
        start=parameters.to_internal(),
        seed=seed,
    )
