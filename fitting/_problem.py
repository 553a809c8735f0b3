"""A fitting problem: a model, the observed curves it must reproduce, and its parameters.

Residual convention (the cost the goodness-of-fit measures assume): for each observed
curve, ``(model - data) * weight`` at every frequency used, concatenated over curves.

Weights: ``1 / std`` where the data give a standard deviation (a range
``[lower, upper]`` counts as ``std = (upper - lower) / 2``); otherwise 1 for a single
curve. When several curves without spread are fitted together, each is divided by
its RMS so that curves in different units (dimensionless, kg, N s/m) count alike.
Phase curves are compared in degrees after wrapping the difference to [-180, 180);
their weight is ``1 / std_phase_deg`` with ``std_phase = (std / modulus) rad``
(first-order propagation of the modulus spread), or ``1 / RMS(phase)`` without it.
"""

from __future__ import annotations

import fnmatch
from collections.abc import Callable
from dataclasses import dataclass, replace
from functools import cache

import jax
import jax.numpy as jnp
import numpy as np

from seatfit._errors import FitError
from seatfit.fitting._parameters import Parameter, Parameters
from seatfit.models import Model, response_curves, response_key

#: Default search box: k and c within this factor of the starting set.
LINK_BOUND_FACTOR = 30.0
#: Default search box for masses (when the data can determine them).
MASS_BOUND_FACTOR = 5.0
#: Fewest frequencies that leave a fit with a residual degree of freedom per parameter.
MINIMUM_POINTS = 5


@dataclass(frozen=True)
class Target:
    """One observed curve: a response key (e.g. ``stht``, ``apparent_mass``, ``stht_phase``)."""

    key: str
    kind: str
    segment: str | None
    quantity: str  # "modulus" or "phase"
    unit: str
    data: np.ndarray  # (F,)
    weight: np.ndarray  # (F,) 1 / sigma
    std: np.ndarray | None  # (F,) or None

    @property
    def label(self) -> str:
        return self.key


@dataclass(frozen=True, eq=False)
class Problem:
    """Everything a fit needs, with the residual as a pure JAX function of the values.

    ``parameters`` are in ``model.parameter_names`` order, so the vector of physical
    values the engine passes to :meth:`residual` is the model's ``theta``.
    ``prior_sd`` (log units) adds rows ``(ln p - ln p0) / prior_sd`` for every free
    parameter, ``p0`` its starting value: a Gaussian prior on log-parameters.
    """

    model: Model
    frequency_hz: np.ndarray
    targets: tuple[Target, ...]
    parameters: Parameters
    prior_sd: float | None = None
    dataset_name: str = ""
    data_sha256: str = ""

    @property
    def points(self) -> int:
        """Number of data residuals (prior rows excluded)."""
        return sum(t.data.size for t in self.targets)

    @property
    def signature(self) -> tuple:
        """What the compiled residual depends on; the arrays are passed as arguments."""
        targets = tuple((t.key, t.kind, t.segment, t.quantity, t.data.size) for t in self.targets)
        free = tuple(self.parameters.names.index(n) for n in self.parameters.free_names)
        return (self.model, targets, free if self.prior_sd is not None else None)

    @property
    def residual_function(self) -> Callable:
        """``fn(theta, *residual_args) -> (N [+ n_free],)``, shared by equal signatures."""
        return _residual_function(self.signature)

    @property
    def residual_args(self) -> tuple:
        """Frequencies (Hz), data (N,), weights (N,) and the prior centre and SD."""
        data = np.concatenate([t.data for t in self.targets])
        weight = np.concatenate([t.weight for t in self.targets])
        free = self.parameters.free_names
        centre = np.log([self.parameters[n].value for n in free])
        return (self.frequency_hz, data, weight, centre, self.prior_sd or 1.0)

    def residual(self, theta) -> jnp.ndarray:
        """Weighted data residuals followed by the prior rows, if any (compiled once per
        signature: called eagerly, each operation would compile one of its own)."""
        return _compiled_residual(self.signature)(theta, *self.residual_args)

    def data_residual(self, theta) -> jnp.ndarray:
        """Weighted data residuals only, (N,)."""
        return self.residual(theta)[: self.points]

    def predict(self, theta) -> dict[str, jnp.ndarray]:
        """Model curve for every target key, (F,) each, in the target's unit."""
        return _predictor(*self.signature[:2])(theta, self.frequency_hz)


def _predict(model: Model, targets: tuple, theta, frequency_hz) -> dict[str, jnp.ndarray]:
    keys = {key: response_key(kind, segment) for key, kind, segment, _, _ in targets}
    curves = response_curves(model, theta, frequency_hz, tuple(dict.fromkeys(keys.values())))
    out = {}
    for key, _, _, quantity, _ in targets:
        z = curves[keys[key]]
        out[key] = jnp.abs(z) if quantity == "modulus" else jnp.degrees(jnp.angle(z))
    return out


@cache
def _predictor(model: Model, targets: tuple) -> Callable:
    """:func:`_predict` compiled once per model and set of targets (reports call it often)."""
    return jax.jit(lambda theta, frequency_hz: _predict(model, targets, theta, frequency_hz))


@cache
def _compiled_residual(signature: tuple) -> Callable:
    return jax.jit(_residual_function(signature))


@cache
def _residual_function(signature: tuple) -> Callable:
    model, targets, prior_index = signature

    def residual(theta, frequency_hz, data, weight, prior_centre, prior_sd):
        curves = _predict(model, targets, theta, frequency_hz)
        diff = jnp.concatenate([curves[key] for key, *_ in targets]) - data
        phase = np.concatenate(
            [np.full(n, quantity == "phase") for _, _, _, quantity, n in targets]
        )
        if phase.any():
            diff = jnp.where(phase, (diff + 180.0) % 360.0 - 180.0, diff)
        r = diff * weight
        if prior_index is None:
            return r
        prior = (jnp.log(jnp.asarray(theta)[np.array(prior_index)]) - prior_centre) / prior_sd
        return jnp.concatenate([r, prior])

    return residual


def default_parameters(
    model: Model,
    start: dict[str, float],
    *,
    masses_free: bool,
    free: list[str] | None = None,
    fix: list[str] | None = None,
) -> Parameters:
    """The default protocol's parameters around ``start`` (physical values, SI).

    k and c free in log space within a factor :data:`LINK_BOUND_FACTOR` of ``start``;
    masses fixed unless ``masses_free`` (then within :data:`MASS_BOUND_FACTOR`);
    then ``free`` and ``fix`` glob patterns (``k_*``, ``m_head``) free or fix by name.
    """
    params = []
    for name in model.parameter_names:
        value = float(start[name])
        is_mass = name.startswith("m_")
        factor = MASS_BOUND_FACTOR if is_mass else LINK_BOUND_FACTOR
        params.append(
            Parameter(
                name=name,
                value=value,
                vary=masses_free or not is_mass,
                lower=value / factor,
                upper=value * factor,
                transform="log",
                unit=model.parameter_units[name],
            )
        )
    for patterns, vary in ((free or [], True), (fix or [], False)):
        for pattern in patterns:
            hits = [i for i, p in enumerate(params) if fnmatch.fnmatchcase(p.name, pattern)]
            if not hits:
                raise FitError(
                    f"pattern '{pattern}' matches no parameter of model '{model.name}'",
                    fix=f"its parameters are {', '.join(model.parameter_names)}; "
                    "globs like 'k_*' work",
                )
            for i in hits:
                params[i] = replace(params[i], vary=vary)
    if not any(p.vary for p in params):
        raise FitError("every parameter is fixed: nothing to fit", fix="free some with `free`")
    return Parameters(params)


def build_targets(
    dataset, responses: list[str] | tuple[str, ...], model: Model
) -> tuple[Target, ...]:
    """Targets for the response keys asked for (``stht``, ``tr_<segment>``,
    ``apparent_mass``, ``impedance``; a ``_phase`` suffix fits the phase instead)."""
    targets = []
    for key in responses:
        quantity = "phase" if key.endswith("_phase") else "modulus"
        base = key[: -len("_phase")] if quantity == "phase" else key
        if base not in dataset.keys():
            raise FitError(
                f"dataset '{dataset.metadata.name}' has no '{base}' curve",
                fix=f"choose from: {', '.join(dataset.keys())}",
            )
        r = dataset.response(base)
        if r.kind == "transmissibility":
            model.part_weights(r.segment)
        std = r.std
        if std is None and r.lower is not None and r.upper is not None:
            std = (r.upper - r.lower) / 2.0
        if quantity == "phase":
            if r.phase_deg is None:
                raise FitError(f"'{base}' has no phase column to fit", fix=f"drop '{key}'")
            data = np.asarray(r.phase_deg, float)
            unit = "deg"
            std = None if std is None else np.degrees(std / r.modulus)
        else:
            data = np.asarray(r.modulus, float)
            unit = r.unit
        if std is not None and not np.all(std > 0):
            raise FitError(
                f"'{base}' has a zero standard deviation, so its weights 1/std are infinite",
                fix="drop the std column for uniform weights, or give positive values",
            )
        targets.append(
            Target(
                key=key,
                kind=r.kind,
                segment=r.segment,
                quantity=quantity,
                unit=unit,
                data=data,
                weight=None if std is None else 1.0 / std,
                std=std,
            )
        )
    if len(targets) > 1:
        targets = [
            t
            if t.weight is not None
            else replace(t, weight=np.full(t.data.size, 1.0 / np.sqrt(np.mean(t.data**2))))
            for t in targets
        ]
    return tuple(
        t if t.weight is not None else replace(t, weight=np.ones(t.data.size)) for t in targets
    )


def build_problem(
    model: Model,
    dataset,
    *,
    responses: list[str] | tuple[str, ...] = ("stht",),
    preset: str | None = None,
    start: dict[str, float] | None = None,
    refine: float | None = None,
    free: list[str] | None = None,
    fix: list[str] | None = None,
    total_mass_kg: float | None = None,
    fmin_hz: float | None = None,
    fmax_hz: float | None = None,
) -> Problem:
    """The default protocol's problem for ``model`` on ``dataset`` (see module docstring).

    Masses are free only when an apparent-mass or impedance curve is fitted; the
    starting set is ``preset`` (or the default set for ``total_mass_kg``, 60 kg by
    default) with ``start`` values (SI) overriding it; the search box is centred on
    it, and ``refine`` (log units) adds the Gaussian prior around it.
    """
    if fmin_hz is not None or fmax_hz is not None:
        dataset = dataset.band(
            fmin_hz if fmin_hz is not None else 0.0,
            fmax_hz if fmax_hz is not None else np.inf,
        )
    if dataset.frequency_hz.size < MINIMUM_POINTS:
        raise FitError(
            f"only {dataset.frequency_hz.size} frequencies in the band, a fit needs at least "
            f"{MINIMUM_POINTS}",
            fix="widen `fmin_hz`/`fmax_hz`",
        )
    if refine is not None and not refine > 0:
        raise FitError(f"refine must be a positive SD in log units, got {refine}")
    targets = build_targets(dataset, tuple(responses), model)
    start = model.parameters(preset, total_mass_kg=total_mass_kg, overrides=start)
    masses_free = any(t.kind in ("apparent_mass", "impedance") for t in targets)
    parameters = default_parameters(model, start, masses_free=masses_free, free=free, fix=fix)
    return Problem(
        model=model,
        frequency_hz=np.asarray(dataset.frequency_hz, float),
        targets=targets,
        parameters=parameters,
        prior_sd=refine,
        dataset_name=dataset.metadata.name,
        data_sha256=dataset.sha256(),
    )
