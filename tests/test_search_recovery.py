"""The search on curves a model can fit exactly: with every segment's transmissibility
and the apparent mass observed (0.5 % noise), generated at parameters hidden in this
test, the default protocol must reach a cost at most the cost at the truth, for every
model order and 5 seeds. (The least-squares optimum is below the truth's cost; a
search that ends above it has missed the global optimum.)"""

from __future__ import annotations

import numpy as np
import pytest

from seatfit import datasets, models
from seatfit.fitting import build_problem, fit

#: A 0.67 Hz grid: with every segment's curve and the apparent mass observed at 0.5 %
#: noise the parameters are well determined (12 curves x 30 points for 11dof).
FREQUENCY_HZ = np.linspace(0.5, 20.0, 30)
NOISE = 0.005
#: Starts per round: fewer than the CLI's 64 so that 20 fits stay affordable; the
#: default budget (24 rounds) and every other setting is the default protocol's.
STARTS = 8


def hidden_parameters(model, seed: int) -> dict:
    """The default set times exp(0.25 z) per parameter: within the box (factor 5 for
    masses, 30 for links) with near certainty (|z| < 6.4 and 13.6)."""
    rng = np.random.default_rng(1000 + seed)
    values = model.default_parameters()
    return {n: v * float(np.exp(0.25 * rng.standard_normal())) for n, v in values.items()}


@pytest.mark.parametrize("seed", range(5))
@pytest.mark.parametrize("name", models.available())
def test_the_search_reaches_the_cost_at_the_truth(name, seed):
    model = models.load(name)
    truth = hidden_parameters(model, seed)
    keys = ["stht" if s == "head" else f"tr_{s}" for s in model.segments]
    data = datasets.synthesize(
        model,
        truth,
        FREQUENCY_HZ,
        responses=[*keys, "apparent_mass"],
        noise=NOISE,
        seed=seed,
        name=f"hidden_{name}_{seed}",
    )
    responses = data.keys()
    result = fit(model, data, responses=responses, starts=STARTS, seed=seed)
    problem = build_problem(model, data, responses=responses)
    r = np.asarray(problem.data_residual(model.vector(truth)))
    cost_at_truth = float(r @ r)
    assert result.criteria.chi_square <= cost_at_truth * (1 + 1e-9), result.multistart.summary()
