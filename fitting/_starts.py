"""Seeded low-discrepancy start designs for multistart fits."""

from __future__ import annotations

import numpy as np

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
    from scipy.stats import qmc  # a second of import, spent only where starts are drawn

    sampler = qmc.Sobol(d=lo.size, scramble=True, seed=seed)
    # Sobol points are balanced in blocks of powers of two; draw the next power and
    # keep the first n so that the design does not depend on a warning-free n.
    points = sampler.random(2 ** int(np.ceil(np.log2(max(n, 1)))))[:n]
    return parameters.free_physical(lo + points * (hi - lo))


#: Physically informed designs: each link's undamped natural frequency
#: sqrt(k / m_upper) / (2 pi) (Hz) and damping ratio c / (2 sqrt(k m_upper)) are drawn
#: log-uniformly from these ranges, which cover the resonances of seated-body curves
#: (0.5-20 Hz data) and under- to over-damped links.
NATURAL_FREQUENCY_HZ = (1.0, 25.0)
DAMPING_RATIO = (0.05, 1.5)


def physical_starts(parameters: Parameters, links, n: int, seed: int) -> np.ndarray:
    """(n, n_free) physical start values drawn by link dynamics rather than by box.

    For every link ``(lower, upper, k, c)`` whose stiffness and damping are free, a
    scrambled Sobol design (seeded) gives its natural frequency and damping ratio in
    :data:`NATURAL_FREQUENCY_HZ` and :data:`DAMPING_RATIO` (log-uniform), converted
    with the start mass of the upper segment, ``m_<upper>`` (kg): ``k = m (2 pi f)^2``
    (N/m), ``c = 2 zeta sqrt(k m)`` (N s/m). Every other free parameter (masses when
    free) is drawn log-uniformly or uniformly over its box from the same design.
    Values outside the box are clipped to it by the engine.
    """
    free = list(parameters.free_names)
    lo, hi = parameters.internal_bounds()
    paired = [
        (link.stiffness_name, link.damping_name, f"m_{link.upper}")
        for link in links
        if link.stiffness_name in free and link.damping_name in free
    ]
    others = [j for j, name in enumerate(free) if not any(name in pair[:2] for pair in paired)]
    dims = 2 * len(paired) + len(others)
    from scipy.stats import qmc  # as in sobol_starts

    sampler = qmc.Sobol(d=dims, scramble=True, seed=seed)
    x = sampler.random(2 ** int(np.ceil(np.log2(max(n, 1)))))[:n]
    u = np.zeros((n, len(free)))
    for column, j in enumerate(others, start=2 * len(paired)):
        if not (np.isfinite(lo[j]) and np.isfinite(hi[j])):
            raise FitError(
                f"a start design needs finite bounds; {free[j]} has none",
                fix="give lower and upper bounds to every free parameter",
            )
        u[:, j] = lo[j] + x[:, column] * (hi[j] - lo[j])
    values = parameters.free_physical(u)
    (f_lo, f_hi), (z_lo, z_hi) = NATURAL_FREQUENCY_HZ, DAMPING_RATIO
    for i, (k_name, c_name, m_name) in enumerate(paired):
        mass_kg = parameters[m_name].value
        f_hz = f_lo * (f_hi / f_lo) ** x[:, 2 * i]
        zeta = z_lo * (z_hi / z_lo) ** x[:, 2 * i + 1]
        k = mass_kg * (2.0 * np.pi * f_hz) ** 2
        values[:, free.index(k_name)] = k
        values[:, free.index(c_name)] = 2.0 * zeta * np.sqrt(k * mass_kg)
    return values


def mixed_starts(parameters: Parameters, links, n: int, seed: int) -> np.ndarray:
    """(n, n_free): :func:`physical_starts` and :func:`sobol_starts` alternating.

    Neither design wins everywhere (link dynamics suit curves with clear resonances,
    the box suits optima far from typical dynamics), so every prefix of the sequence
    holds both in equal parts, and a search in rounds sees both in every round.
    """
    if not any(
        link.stiffness_name in parameters.free_names for link in links
    ):  # nothing to draw by dynamics: the box alone
        return sobol_starts(parameters, n, seed)
    physical = physical_starts(parameters, links, (n + 1) // 2, seed)
    box = sobol_starts(parameters, n // 2, seed)
    out = np.empty((n, parameters.n_free))
    out[0::2], out[1::2] = physical, box
    return out
