"""Named fit parameters and the map between the optimiser's vector and their values.

The optimiser works on ``u`` (n_free,), the *internal* coordinates of the free
parameters: ``u = value`` for ``transform="none"`` and ``u = ln(value)`` for
``transform="log"``. :meth:`Parameters.to_physical` turns ``u`` into the values of
*all* parameters in their order (P,), physical units: fixed parameters keep their
value, a tied parameter is ``ratio * value of its master``, log parameters are
``exp(u)``.

A parameter is free when ``vary`` is true and it is not tied. A tied parameter
follows its master; its own ``vary``, bounds and transform are not used (put bounds
on the master). Masters cannot themselves be tied.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from seatfit._errors import FitError

TRANSFORMS = ("none", "log")


@dataclass(frozen=True)
class Parameter:
    """One named parameter.

    ``value``, ``lower``, ``upper`` and ``stderr`` are in the physical unit ``unit``
    (SI). ``transform="log"`` fits ``ln(value)`` (requires ``value > 0`` and
    ``lower >= 0``). ``tie="other"`` makes this parameter ``ratio * other``.
    ``stderr`` is filled in fit results (standard error, same unit as ``value``).
    """

    name: str
    value: float
    vary: bool = True
    lower: float = -math.inf
    upper: float = math.inf
    transform: str = "none"
    tie: str | None = None
    ratio: float = 1.0
    unit: str = ""
    stderr: float | None = None

    @property
    def free(self) -> bool:
        """True when the optimiser moves this parameter (varies and is not tied)."""
        return self.vary and self.tie is None


class Layout(NamedTuple):
    """The static (hashable) structure of a :class:`Parameters`, used to compile.

    ``free_index``: position of each free parameter among all P; ``log_free``: whether
    each free parameter is log-transformed; ``ties``: ``(index, master_index, ratio)``.
    """

    size: int
    free_index: tuple[int, ...]
    log_free: tuple[bool, ...]
    ties: tuple[tuple[int, int, float], ...]


def expand(layout: Layout, u, base) -> jnp.ndarray:
    """Physical values of all parameters (P,) from internal free coordinates ``u``.

    ``base`` (P,) holds the physical values used for the parameters that are not
    free. Pure JAX: jit-, vmap- and differentiation-friendly.
    """
    u = jnp.asarray(u)
    x = jnp.asarray(base, dtype=u.dtype)
    if layout.free_index:
        log = np.asarray(layout.log_free)
        free = jnp.where(log, jnp.exp(jnp.where(log, u, 0.0)), u)
        x = x.at[np.asarray(layout.free_index)].set(free)
    for index, master, ratio in layout.ties:
        x = x.at[index].set(ratio * x[master])
    return x


_compiled_expand = jax.jit(expand, static_argnums=0)


def _where(name: str) -> str:
    return f"parameter '{name}'"


def _check_parameter(p: Parameter) -> None:
    where = _where(p.name)
    for label in ("value", "lower", "upper", "ratio"):
        if isinstance(getattr(p, label), bool) or not isinstance(
            getattr(p, label), int | float | np.floating | np.integer
        ):
            raise FitError(f"{label} must be a number, got {getattr(p, label)!r}", where=where)
    if not math.isfinite(p.value):
        raise FitError(
            f"value {p.value} is not finite", where=where, fix="give a finite start value"
        )
    if math.isnan(p.lower) or math.isnan(p.upper):
        raise FitError("a bound is NaN", where=where, fix="use -inf/inf for no bound")
    if p.transform not in TRANSFORMS:
        raise FitError(
            f"unknown transform '{p.transform}'",
            where=where,
            fix=f"use one of: {', '.join(TRANSFORMS)}",
        )
    if p.tie is not None:
        if not math.isfinite(p.ratio):
            raise FitError(f"tie ratio {p.ratio} is not finite", where=where)
        return
    if not p.lower <= p.upper:
        raise FitError(
            f"lower bound {p.lower} is above upper bound {p.upper}",
            where=where,
            fix="swap the bounds",
        )
    if p.vary and p.lower == p.upper:
        raise FitError(
            f"lower and upper bounds are both {p.lower}",
            where=where,
            fix="set vary=False to hold a parameter constant",
        )
    if not p.lower <= p.value <= p.upper:
        raise FitError(
            f"value {p.value} is outside its bounds [{p.lower}, {p.upper}]",
            where=where,
            fix="move the value inside the bounds or widen them",
        )
    if p.transform == "log" and not (p.value > 0 and p.lower >= 0):
        raise FitError(
            f"transform 'log' needs value > 0 and lower >= 0, got value {p.value}, lower {p.lower}",
            where=where,
            fix="use transform='none' for a parameter that can be zero or negative",
        )


@dataclass(frozen=True)
class Parameters:
    """An ordered, immutable, validated collection of :class:`Parameter`.

    ``Parameters([Parameter("a", 1.0), Parameter("b", 2.0, tie="a", ratio=0.5)])``.
    Tied values are resolved on construction (``b.value == 0.5 * a.value``). Invalid
    input raises :class:`~seatfit.FitError` with one line naming the parameter.
    """

    items: tuple[Parameter, ...] = field(default=())

    def __post_init__(self):
        items = tuple(self.items)
        for p in items:
            if not isinstance(p, Parameter):
                raise FitError(f"expected Parameter objects, got {type(p).__name__}")
            if not isinstance(p.name, str) or not p.name:
                raise FitError(f"a parameter name must be a non-empty string, got {p.name!r}")
            _check_parameter(p)
        names = [p.name for p in items]
        seen = set()
        for name in names:
            if name in seen:
                raise FitError(f"parameter name '{name}' appears twice", fix="rename one of them")
            seen.add(name)
        by_name = {p.name: p for p in items}
        resolved = []
        for p in items:
            if p.tie is not None:
                master = by_name.get(p.tie)
                if master is None or p.tie == p.name:
                    raise FitError(
                        f"tied to unknown parameter '{p.tie}'",
                        where=_where(p.name),
                        fix=f"tie to one of: {', '.join(n for n in names if n != p.name)}",
                    )
                if master.tie is not None:
                    raise FitError(
                        f"tied to '{p.tie}', which is itself tied to '{master.tie}'",
                        where=_where(p.name),
                        fix=f"tie '{p.name}' directly to '{master.tie}'",
                    )
                p = replace(p, value=float(p.ratio * master.value))
            resolved.append(p)
        object.__setattr__(self, "items", tuple(resolved))

    # -- collection ---------------------------------------------------------------
    def __iter__(self) -> Iterator[Parameter]:
        return iter(self.items)

    def __len__(self) -> int:
        return len(self.items)

    def __contains__(self, name: object) -> bool:
        return any(p.name == name for p in self.items)

    def __getitem__(self, name: str) -> Parameter:
        for p in self.items:
            if p.name == name:
                return p
        raise FitError(f"no parameter named '{name}'", fix=f"use one of: {', '.join(self.names)}")

    @property
    def names(self) -> tuple[str, ...]:
        """All parameter names, in order."""
        return tuple(p.name for p in self.items)

    @property
    def free_names(self) -> tuple[str, ...]:
        """Names of the free parameters, in order (the order of ``u``)."""
        return tuple(p.name for p in self.items if p.free)

    @property
    def n_free(self) -> int:
        return len(self.free_names)

    @property
    def values(self) -> dict[str, float]:
        """Physical values of all parameters (ties resolved)."""
        return {p.name: p.value for p in self.items}

    def replace(self, name: str, **changes) -> Parameters:
        """A copy with the fields ``changes`` of parameter ``name`` replaced."""
        if name not in self:
            raise FitError(
                f"no parameter named '{name}'", fix=f"use one of: {', '.join(self.names)}"
            )
        return Parameters(tuple(replace(p, **changes) if p.name == name else p for p in self.items))

    def with_values(self, values: Mapping[str, float]) -> Parameters:
        """A copy with new physical values for the named (untied) parameters."""
        for name in values:
            if self[name].tie is not None:
                raise FitError(
                    f"parameter '{name}' is tied to '{self[name].tie}'; its value follows it",
                    fix=f"set the value of '{self[name].tie}' instead",
                )
        return Parameters(
            tuple(
                replace(p, value=float(values[p.name]), stderr=None) if p.name in values else p
                for p in self.items
            )
        )

    # -- internal coordinates -----------------------------------------------------
    @cached_property
    def layout(self) -> Layout:
        """The static structure used to compile (hashable)."""
        index = {p.name: i for i, p in enumerate(self.items)}
        free = [i for i, p in enumerate(self.items) if p.free]
        return Layout(
            size=len(self.items),
            free_index=tuple(free),
            log_free=tuple(self.items[i].transform == "log" for i in free),
            ties=tuple(
                (i, index[p.tie], float(p.ratio)) for i, p in enumerate(self.items) if p.tie
            ),
        )

    def base_values(self) -> np.ndarray:
        """Physical values of all parameters (P,), float64."""
        return np.array([p.value for p in self.items], dtype=np.float64)

    def _log_mask(self) -> np.ndarray:
        return np.array(self.layout.log_free, dtype=bool)

    def to_internal(self, values: Mapping[str, float] | Iterable | None = None) -> np.ndarray:
        """Internal coordinates ``u`` of the free parameters.

        ``values``: ``None`` (the current values), a mapping ``name -> physical value``
        (missing free names keep their current value) or an array (..., n_free) of
        physical values of the free parameters. Returns (..., n_free) float64.
        """
        if values is None:
            physical = np.array([self[n].value for n in self.free_names], dtype=np.float64)
        elif isinstance(values, Mapping):
            physical = np.array(
                [float(values.get(n, self[n].value)) for n in self.free_names], dtype=np.float64
            )
        else:
            physical = np.asarray(values, dtype=np.float64)
            if physical.shape[-1:] != (self.n_free,):
                raise FitError(
                    f"expected values of the {self.n_free} free parameters, got shape "
                    f"{physical.shape}",
                    fix=f"give one column per free parameter: {', '.join(self.free_names)}",
                )
        log = self._log_mask()
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(log, np.log(np.where(log, physical, 1.0)), physical)

    def free_physical(self, u) -> np.ndarray:
        """Physical values (..., n_free) of the free parameters from ``u`` (numpy)."""
        u = np.asarray(u, dtype=np.float64)
        log = self._log_mask()
        return np.where(log, np.exp(np.where(log, u, 0.0)), u)

    def to_physical(self, u) -> jnp.ndarray:
        """Physical values of all parameters (P,) from ``u`` (n_free,); pure JAX,
        compiled once per layout (called eagerly, each of :func:`expand`'s operations
        would compile one of its own)."""
        return _compiled_expand(self.layout, u, self.base_values())

    def transform_jacobian(self, u) -> np.ndarray:
        """d physical / d u (P, n_free) at ``u``: the delta-method map for errors."""
        layout = self.layout
        physical = self.free_physical(u)
        g = np.zeros((layout.size, len(layout.free_index)))
        for j, (i, log) in enumerate(zip(layout.free_index, layout.log_free, strict=True)):
            g[i, j] = physical[j] if log else 1.0
        for index, master, ratio in layout.ties:
            g[index] = ratio * g[master]
        return g

    def internal_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Bounds (lo, hi) of ``u``, each (n_free,): ln of the bounds for log parameters."""
        free = [self[n] for n in self.free_names]
        lower = np.array([p.lower for p in free], dtype=np.float64)
        upper = np.array([p.upper for p in free], dtype=np.float64)
        log = self._log_mask()
        with np.errstate(divide="ignore"):
            lo = np.where(log, np.log(np.where(log, lower, 1.0)), lower)
            hi = np.where(log, np.log(np.where(log, upper, 1.0)), upper)
        return lo, hi
