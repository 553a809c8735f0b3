"""Seeded low-discrepancy start designs for multistart fits."""

from __future__ import annotations

import numpy as np
import scipy.stats

from seatfit._errors import FitError
from seatfit.fitting._parameters import Parameters


def sobol_starts(parameters: Parameters, n: int, seed: int) -> np.ndarray:
    """(n, n_free) physical start values from a scrambled Sobol design (seeded).

    The design fills the internal box (log-uniform for log-transformed parameters,
    uniform otherwise); every free parameter needs finite bounds.
    """
    lo, hi = parameters.internal_bounds()
    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        missing = [
            n
            for n, a, b in zip(parameters.free_names, lo, hi, strict=True)
            if not (np.isfinite(a) and np.isfinite(b))
        ]
        raise FitError(
            f"a start design needs finite bounds; {', '.join(missing)} have none",
            fix="give lower and upper bounds to every free parameter",
        )
    sampler = scipy.stats.qmc.Sobol(d=lo.size, scramble=True, seed=seed)
    # Sobol points are balanced in blocks of powers of two; draw the next power and
    # keep the first n so that the design does not depend on a warning-free n.
    points = sampler.random(2 ** int(np.ceil(np.log2(max(n, 1)))))[:n]
    return parameters.free_physical(lo + points * (hi - lo))
