"""How well a parameter vector reproduces a problem's curves: the one computation that
``fit`` (at its optimum) and ``evaluate`` (at given values) share."""

from __future__ import annotations

import numpy as np

from seatfit.fitting._problem import Problem
from seatfit.results import (
    Curve,
    GoodnessOfFit,
    InformationCriteria,
    goodness_of_fit,
    information_criteria,
)


def assess(
    problem: Problem, theta, data_residual, free_parameters: int
) -> tuple[tuple[Curve, ...], tuple[GoodnessOfFit, ...], InformationCriteria]:
    """Model curves, goodness of fit per target and information criteria at ``theta``.

    ``theta`` holds every parameter in ``model.parameter_names`` order (SI units);
    ``data_residual`` (N,) the weighted data residuals there (the engine's at an
    optimum, :meth:`Problem.data_residual` otherwise), whose sum of squares is the RSS
    of the criteria with ``free_parameters`` free parameters.
    """
    curves_model = {key: np.asarray(v) for key, v in problem.predict(theta).items()}
    curves, goodness = [], []
    for tg in problem.targets:
        curves.append(
            Curve(
                key=tg.key,
                unit=tg.unit,
                data=tg.data,
                std=tg.std,
                model=curves_model[tg.key],
                weight=tg.weight,
            )
        )
        goodness.append(
            goodness_of_fit(tg.key, tg.unit, problem.frequency_hz, tg.data, curves_model[tg.key])
        )
    residual = np.asarray(data_residual, dtype=np.float64)
    rss = float(residual @ residual)
    criteria = information_criteria(rss, problem.points, int(free_parameters))
    return tuple(curves), tuple(goodness), criteria
