"""The model description: segments, links, parameters and presets.

A :class:`Model` is immutable data read from a TOML file (see ``_loader.py``). It
knows its parameter layout and how to assemble its matrices; the frequency responses
themselves are pure JAX functions in ``_response.py``.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from seatfit._errors import ModelError
from seatfit.models._regions import part_weights

SEAT = "seat"
#: Kinds of frequency response a model computes (``Model.response``).
KINDS = ("transmissibility", "apparent_mass", "impedance")

#: Unit of each parameter kind, keyed by the name prefix.
UNITS = {"m": "kg", "k": "N/m", "c": "N s/m"}


def parameter_unit(name: str) -> str:
    """The SI unit of a parameter from its name prefix (``m_`` kg, ``k_`` N/m, ``c_`` N s/m)."""
    return UNITS[name.split("_", 1)[0]]


@dataclass(frozen=True)
class Link:
    """A spring (``k``) and a damper (``c``) in parallel between two nodes.

    ``lower`` is the node nearer the seat (``"seat"`` for a link to the base);
    ``upper`` is always a segment.
    """

    lower: str
    upper: str
    note: str = ""

    @property
    def stiffness_name(self) -> str:
        """Parameter name of the stiffness in N/m, e.g. ``k_seat_pelvis``."""
        return f"k_{self.lower}_{self.upper}"

    @property
    def damping_name(self) -> str:
        """Parameter name of the damping in N s/m, e.g. ``c_seat_pelvis``."""
        return f"c_{self.lower}_{self.upper}"


@dataclass(frozen=True)
class Preset:
    """A named parameter set from the literature.

    ``checked`` is true only where the values were compared with the original
    publication within this project.
    """

    name: str
    source: str
    checked: bool
    values: Mapping[str, float]
    notes: str = ""


@dataclass(frozen=True, eq=False)
class Model:
    """A lumped-parameter model of the seated human, excited vertically by the seat.

    Identity-hashed so that it can be a static argument of ``jax.jit``; models loaded
    by name are cached, so ``load("4dof") is load("4dof")``.
    """

    name: str
    title: str
    description: str
    topology_rationale: str
    segments: tuple[str, ...]
    links: tuple[Link, ...]
    mass_fractions: tuple[float, ...]
    reference_total_mass_kg: float
    reference_link_values: Mapping[str, float]
    presets: Mapping[str, Preset] = field(default_factory=dict)
    mass_split_source: str = ""
    path: str = ""
    #: Per segment, the body regions (``models/regions.toml``) it lumps.
    segment_regions: tuple[tuple[str, ...], ...] = ()

    @property
    def dof(self) -> int:
        """Number of degrees of freedom (= number of segments)."""
        return len(self.segments)

    @cached_property
    def mass_names(self) -> tuple[str, ...]:
        return tuple(f"m_{s}" for s in self.segments)

    @cached_property
    def parameter_names(self) -> tuple[str, ...]:
        """Masses in segment order, then ``k``, ``c`` of each link in link order."""
        names = list(self.mass_names)
        for link in self.links:
            names += [link.stiffness_name, link.damping_name]
        return tuple(names)

    @cached_property
    def parameter_units(self) -> dict[str, str]:
        return {name: parameter_unit(name) for name in self.parameter_names}

    @cached_property
    def _index(self) -> dict[str, int]:
        return {name: i for i, name in enumerate(self.parameter_names)}

    def segment_index(self, segment: str) -> int:
        """Position of ``segment`` in :attr:`segments` (and in transmissibility columns)."""
        try:
            return self.segments.index(segment)
        except ValueError:
            raise ModelError(
                f"model '{self.name}' has no segment '{segment}'",
                fix=f"use one of: {', '.join(self.segments)}",
            ) from None

    def part_weights(self, part: str) -> tuple[float, ...]:
        """How the model predicts the motion of body part ``part``, (n,) shares ``a_j``.

        ``part`` is a segment name (one-hot), a body region or a group of regions
        (``models/regions.toml``): its transmissibility is the centre-of-mass motion
        ``sum_j a_j m_j H_j / sum_j a_j m_j`` of the model's segments.
        """
        return part_weights(self.segments, self.segment_regions, part, self.name)

    def default_parameters(self, total_mass_kg: float = 60.0) -> dict[str, float]:
        """The literature-free starting set, scaled to ``total_mass_kg``.

        Masses follow the documented body-mass split (``mass_fractions``); stiffness
        and damping are the reference values for ``reference_total_mass_kg`` scaled by
        the same factor as the masses, which keeps every natural frequency and damping
        ratio (and therefore every transmissibility) unchanged.
        """
        total_mass_kg = float(total_mass_kg)
        if not np.isfinite(total_mass_kg) or total_mass_kg <= 0:
            raise ModelError(
                f"total seated mass must be a positive number of kg, got {total_mass_kg}",
                fix="give e.g. 60",
            )
        scale = total_mass_kg / self.reference_total_mass_kg
        values = {
            m: f * total_mass_kg for m, f in zip(self.mass_names, self.mass_fractions, strict=True)
        }
        values.update({n: v * scale for n, v in self.reference_link_values.items()})
        return {name: values[name] for name in self.parameter_names}

    def parameters(
        self,
        preset: str | None = None,
        *,
        total_mass_kg: float | None = None,
        overrides: Mapping[str, float] | None = None,
    ) -> dict[str, float]:
        """A complete parameter set: a preset (or the default set), then overrides.

        ``total_mass_kg`` is only allowed with the default set (a preset's masses are
        part of the literature values).
        """
        if preset is None or preset == "default":
            values = self.default_parameters(60.0 if total_mass_kg is None else total_mass_kg)
        else:
            if total_mass_kg is not None:
                raise ModelError(
                    "a total mass cannot be combined with a preset",
                    fix="drop the total mass, or override masses with m_<segment>=VALUE",
                )
            if preset not in self.presets:
                raise ModelError(
                    f"model '{self.name}' has no preset '{preset}'",
                    fix=f"use one of: default, {', '.join(self.presets)}"
                    if self.presets
                    else "use default, its only parameter set",
                )
            values = dict(self.presets[preset].values)
        for name, value in (overrides or {}).items():
            self.check_value(name, value)
            values[name] = float(value)
        return values

    def check_value(self, name: str, value: float) -> None:
        """Raise :class:`ModelError` unless ``name`` is a parameter and ``value`` > 0."""
        if name not in self._index:
            from difflib import get_close_matches

            close = get_close_matches(name, self.parameter_names, n=1)
            hint = (
                f"did you mean '{close[0]}'?"
                if close
                else f"its parameters are {', '.join(self.parameter_names)}"
            )
            raise ModelError(f"model '{self.name}' has no parameter '{name}'", fix=hint)
        value = float(value)
        if not np.isfinite(value) or value <= 0:
            raise ModelError(
                f"parameter '{name}' must be a positive finite number "
                f"({parameter_unit(name)}), got {value}",
                fix="every mass, stiffness and damping of a model is positive",
            )

    def vector(self, params: Mapping[str, float] | np.ndarray) -> np.ndarray:
        """Parameters as a float64 vector in :attr:`parameter_names` order.

        A mapping must name every parameter; an array must have ``P`` entries in its
        last axis (leading batch axes are kept).
        """
        if isinstance(params, Mapping):
            missing = [n for n in self.parameter_names if n not in params]
            if missing:
                raise ModelError(
                    f"model '{self.name}' needs a value for {', '.join(missing)}",
                    fix="start from model.default_parameters() and change what you need",
                )
            for name, value in params.items():
                self.check_value(name, value)
            return np.array([float(params[n]) for n in self.parameter_names])
        theta = np.asarray(params, dtype=np.float64)
        if theta.shape[-1:] != (len(self.parameter_names),):
            raise ModelError(
                f"model '{self.name}' has {len(self.parameter_names)} parameters, "
                f"got an array of shape {theta.shape}",
                fix="order values as model.parameter_names",
            )
        return theta

    @cached_property
    def structure(self) -> Structure:
        """Constant index and incidence arrays used to assemble the matrices."""
        return Structure.of(self)

    def matrices(self, params: Mapping[str, float] | np.ndarray):
        """Assembled ``M, K, C`` (n x n) and seat input vectors ``kb, cb`` (n,), numpy.

        ``M z'' + C z' + K z = kb z0 + cb z0'`` with z0 the seat displacement.
        """
        theta = self.vector(params)
        s = self.structure
        m, k, c = theta[s.mass_index], theta[s.stiffness_index], theta[s.damping_index]
        E = s.incidence
        return (
            np.diag(m),
            E.T @ (k[:, None] * E),
            E.T @ (c[:, None] * E),
            E.T @ (k * s.seat_link),
            E.T @ (c * s.seat_link),
        )

    def response(self, params, frequency_hz, kind: str = "transmissibility") -> np.ndarray:
        """Complex frequency response as numpy (see :func:`seatfit.models.response_function`).

        ``transmissibility``: shape (..., F, n), one column per segment;
        ``apparent_mass`` (kg) and ``impedance`` (N s/m): shape (..., F).
        """
        from seatfit.models._response import response_function

        theta = self.vector(params)
        f = _check_frequencies(frequency_hz)
        return np.asarray(response_function(self, kind, jit=True)(theta, f))

    def __repr__(self) -> str:
        return f"Model({self.name!r}, dof={self.dof}, parameters={len(self.parameter_names)})"


def _check_frequencies(frequency_hz) -> np.ndarray:
    f = np.asarray(frequency_hz, dtype=np.float64)
    if f.ndim == 0:
        f = f[None]
    if not np.all(np.isfinite(f)) or np.any(f < 0):
        raise ModelError("frequencies must be finite and non-negative (Hz)")
    return f


@dataclass(frozen=True, eq=False)
class Structure:
    """Index arrays of a model's parameter vector and its link incidence matrix.

    ``incidence`` (L, n): row l is ``e_upper - e_lower`` (``e_upper`` alone for a link
    to the seat), so ``K = E^T diag(k) E``; ``seat_link`` (L,) is 1 for links to the
    seat, so ``kb = E^T (k * seat_link)``.
    """

    mass_index: np.ndarray
    stiffness_index: np.ndarray
    damping_index: np.ndarray
    incidence: np.ndarray
    seat_link: np.ndarray

    @classmethod
    def of(cls, model: Model) -> Structure:
        n, L = model.dof, len(model.links)
        incidence = np.zeros((L, n))
        seat_link = np.zeros(L)
        for row, link in enumerate(model.links):
            incidence[row, model.segments.index(link.upper)] = 1.0
            if link.lower == SEAT:
                seat_link[row] = 1.0
            else:
                incidence[row, model.segments.index(link.lower)] = -1.0
        return cls(
            mass_index=np.arange(n),
            stiffness_index=n + 2 * np.arange(L),
            damping_index=n + 2 * np.arange(L) + 1,
            incidence=incidence,
            seat_link=seat_link,
        )
