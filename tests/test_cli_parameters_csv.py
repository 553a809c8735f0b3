"""``parameters.csv`` is written without pandas, and is the text pandas would write."""

from __future__ import annotations

import math
from types import SimpleNamespace

from seatfit.fitting import Estimate, FitResult
from seatfit.reports import parameters_csv


def estimate(name: str, unit: str, value: float, **changes) -> Estimate:
    fields = dict(
        name=name,
        unit=unit,
        value=value,
        vary=True,
        stderr=0.1 * value,
        lower95=0.8 * value,
        upper95=1.25 * value,
        bound_lower=value / 30,
        bound_upper=value * 30,
        flagged=False,
        at_bound=False,
        ambiguous=False,
    )
    return Estimate(**(fields | changes))


def test_parameters_csv_is_the_pandas_text():
    estimates = (
        estimate("m_pelvis", "kg", 35.4, vary=False, stderr=0.0),
        # 12 significant digits: the 10-digit rounding shows.
        estimate("k_seat_pelvis", "N/m", 123456.789012, flagged=True),
        # An undetermined parameter: infinite interval and a NaN standard error.
        estimate("c_seat_pelvis", "N s/m", 1.0e-7, stderr=math.nan, upper95=math.inf),
        estimate("c_a_b", "N s/m", 2.5, lower95=-math.inf, at_bound=True, ambiguous=True),
    )
    # FitResult.to_dataframe reads only the estimates.
    frame = FitResult.to_dataframe(SimpleNamespace(estimates=estimates))
    assert parameters_csv(estimates) == frame.to_csv(float_format="%.10g")
