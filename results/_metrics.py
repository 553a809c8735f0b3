"""Goodness-of-fit measures and information criteria (formulas of domain.md)."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np


@dataclass(frozen=True)
class GoodnessOfFit:
    """Agreement of a model curve with a data curve over the frequencies used.

    ``fit_percent = (1 - ||y - yhat|| / ||y - ybar||) * 100`` (MATLAB's NRMSE fit, can
    be negative); ``r_squared = 1 - ||y - yhat||^2 / ||y - ybar||^2``; ``rmse`` and
    ``max_error`` in the unit of the response; peak frequency (Hz) and peak value of
    the data and of the model.
    """

    response: str
    unit: str
    points: int
    fit_percent: float
    r_squared: float
    rmse: float
    max_error: float
    peak_frequency_data_hz: float
    peak_value_data: float
    peak_frequency_model_hz: float
    peak_value_model: float

    def to_dict(self) -> dict:
        return asdict(self)


def goodness_of_fit(
    response: str, unit: str, frequency_hz: np.ndarray, data: np.ndarray, model: np.ndarray
) -> GoodnessOfFit:
    """Goodness of fit of ``model`` to ``data`` (both (F,), same unit) at ``frequency_hz``."""
    y, yhat = np.asarray(data, float), np.asarray(model, float)
    error = np.linalg.norm(y - yhat)
    spread = np.linalg.norm(y - y.mean())
    i, j = int(np.argmax(y)), int(np.argmax(yhat))
    return GoodnessOfFit(
        response=response,
        unit=unit,
        points=int(y.size),
        fit_percent=float((1.0 - error / spread) * 100.0),
        r_squared=float(1.0 - error**2 / spread**2),
        rmse=float(np.sqrt(np.mean((y - yhat) ** 2))),
        max_error=float(np.max(np.abs(y - yhat))),
        peak_frequency_data_hz=float(frequency_hz[i]),
        peak_value_data=float(y[i]),
        peak_frequency_model_hz=float(frequency_hz[j]),
        peak_value_model=float(yhat[j]),
    )


@dataclass(frozen=True)
class InformationCriteria:
    """Gaussian least-squares criteria from the weighted RSS of N points, k free parameters.

    ``aic = N ln(RSS/N) + 2k``; ``aicc = aic + 2k(k+1)/(N-k-1)`` (infinite when
    N <= k + 1); ``bic = N ln(RSS/N) + k ln N``; ``chi_square = RSS`` and
    ``reduced_chi_square = RSS / (N - k)``.
    """

    points: int
    free_parameters: int
    chi_square: float
    reduced_chi_square: float
    aic: float
    aicc: float
    bic: float

    def to_dict(self) -> dict:
        return asdict(self)


def information_criteria(rss: float, points: int, free_parameters: int) -> InformationCriteria:
    n, k = int(points), int(free_parameters)
    log_likelihood_term = n * math.log(rss / n)
    aic = log_likelihood_term + 2 * k
    aicc = aic + 2 * k * (k + 1) / (n - k - 1) if n > k + 1 else math.inf
    return InformationCriteria(
        points=n,
        free_parameters=k,
        chi_square=float(rss),
        reduced_chi_square=float(rss / (n - k)) if n > k else math.inf,
        aic=float(aic),
        aicc=float(aicc),
        bic=float(log_likelihood_term + k * math.log(n)),
    )
