"""Synthetic curves from a model, with documented noise and the truth in the metadata.

Noise model (complex log-normal, per point): with the exact complex response ``H``
at each frequency and ``e1, e2`` independent standard normal draws,

    H_noisy = H * exp(noise * (e1 + j e2))

so the modulus is ``|H| exp(noise e1)`` (multiplicative log-normal, relative standard
deviation ``noise``) and the phase is ``arg H + noise e2`` radians (additive normal,
standard deviation ``noise * 180 / pi`` degrees), reported as a principal value in
(-180, 180] degrees. Draws are independent per point and per response and come from
``numpy.random.default_rng(seed)``, response by response in the order asked for, an
array (2, F) each (row 0 for the modulus, row 1 for the phase). The ``std`` column is
``noise * |H|``, the first-order standard deviation of the noisy modulus (the exact
log-normal value is larger by a factor ``1 + 3 noise^2 / 4`` to second order, 0.03 %
at 2 %); with ``noise = 0`` the curves are the exact responses and there is no ``std``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

from seatfit._errors import DatasetError
from seatfit.datasets._columns import kind_of
from seatfit.datasets._dataset import Dataset, Response
from seatfit.datasets._metadata import Metadata

DEFAULT_RESPONSES = ("stht", "apparent_mass")
GENERATOR = (
    "seatfit.datasets.synthesize: H_noisy = H exp(noise (e1 + j e2)), e1, e2 ~ N(0, 1) "
    "independent per point and response, numpy default_rng(seed); std = noise |H|"
)


def default_frequencies() -> np.ndarray:
    """0.5-20 Hz, 200 points, linear (Hz): the band of typical whole-body data."""
    return np.linspace(0.5, 20.0, 200)


def exact_responses(model, theta, frequency_hz, keys: Sequence[str]) -> dict[str, np.ndarray]:
    """The model's complex responses (F,) for response keys ``stht``, ``tr_<part>``,
    ``apparent_mass`` (kg) and ``impedance`` (N s/m): :func:`seatfit.models.curves_of`."""
    from seatfit import models

    return models.curves_of(model, theta, frequency_hz, keys)


def synthesize(
    model,
    parameters: Mapping[str, float] | None = None,
    frequency_hz=None,
    *,
    responses: Sequence[str] = DEFAULT_RESPONSES,
    noise: float = 0.03,
    seed: int = 0,
    name: str | None = None,
) -> Dataset:
    """A synthetic dataset from ``model`` (a :class:`~seatfit.models.Model`, bundled
    name or ``.toml`` path) with complete ``parameters`` in SI units (default: the
    model's default set for 60 kg), at ``frequency_hz`` (default
    :func:`default_frequencies`), noise as in the module docstring. The metadata
    records the truth: model, parameters, noise, seed and generator.
    """
    from seatfit import models

    if not isinstance(model, models.Model):
        model = models.load(model)
    values = model.default_parameters() if parameters is None else dict(parameters)
    theta = model.vector(values)
    f = default_frequencies() if frequency_hz is None else np.asarray(frequency_hz, float)
    noise = float(noise)
    if not (np.isfinite(noise) and noise >= 0):
        raise DatasetError(f"noise must be a finite number >= 0, got {noise}", fix="e.g. 0.03")
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
        raise DatasetError(f"seed must be a non-negative integer, got {seed!r}")
    keys = tuple(dict.fromkeys(responses))
    if not keys:
        raise DatasetError("no response asked for", fix=f"e.g. {', '.join(DEFAULT_RESPONSES)}")
    exact = exact_responses(model, theta, f, keys)
    rng = np.random.default_rng(seed)
    curves = []
    for key, h in exact.items():
        e = rng.standard_normal((2, f.size))
        curves.append(
            Response(
                *kind_of(key),
                modulus=np.abs(h) * np.exp(noise * e[0]),
                phase_deg=np.degrees(np.angle(h * np.exp(1j * noise * e[1]))),
                std=noise * np.abs(h) if noise > 0 else None,
            )
        )
    truth = {
        "model": model.name,
        "parameters": {n: float(v) for n, v in zip(model.parameter_names, theta, strict=True)},
        "noise": noise,
        "seed": int(seed),
        "generator": GENERATOR,
    }
    if not (model.name in models.available() and models.load(model.name) is model):
        truth["model_file"] = model.path
    metadata = Metadata(
        name=name or f"synthetic_{model.name}",
        source=f"synthetic, seatfit.datasets.synthesize from model '{model.name}'",
        posture="seated, vertical seat vibration (model)",
        excitation="any (linear model)",
        notes=f"{noise:g} relative log-normal noise per point, seed {seed}; truth in [truth]",
        synthetic=True,
        truth=truth,
    )
    note = f"synthesized from model '{model.name}' with noise {noise:g}, seed {seed}"
    return Dataset(f, tuple(curves), metadata, (note,))
