"""Goodness of fit of given parameter sets on a dataset, without fitting.

The source study's whole result is such a table: literature parameter sets against a
measured curve. Each parameter set (a model's default set or a preset, with optional
overrides; the parameters of a saved fit, e.g. one subject's fit applied to another)
is put into the fitting problem the default protocol builds for the same data and
responses (same weights, same band), and assessed by the code a fit uses at its
optimum (``_assess.py``): every goodness-of-fit measure of every response and the
information criteria.

Free parameters in the criteria: a parameter set that was not estimated from these
data has no in-sample optimism to penalise, so ``k = 0`` (AIC = N ln(RSS/N)); a saved
fit of these very data (same SHA-256 of the data fitted) keeps its own free-parameter
count, so that it reproduces its fit's numbers. The rows are ranked by ``criterion``
like a ranking's and carry the same columns (the hold-out error and identifiability,
which need refits or a Jacobian, are empty).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from seatfit import datasets, models
from seatfit._errors import FitError
from seatfit._io import write_text
from seatfit.fitting._assess import assess
from seatfit.fitting._fit import resolve_model
from seatfit.fitting._problem import build_problem
from seatfit.fitting._rank import CRITERIA, ranked, table_row
from seatfit.fitting._versions import package_versions
from seatfit.results import (
    COLUMNS,
    Curve,
    FitResult,
    GoodnessOfFit,
    InformationCriteria,
    json_ready,
)

SCHEMA = "seatfit.evaluation"
SCHEMA_VERSION = 1


@dataclass(frozen=True)
class ParameterSet:
    """A model and a complete set of its parameters (SI units) to evaluate.

    ``label`` names the row (``4dof``, ``4dof:wan_schimmels_1995``, ``4dof (fit.json)``);
    ``source`` says where the values come from; ``free_parameters`` is ``None`` except
    for a saved fit (its free-parameter count) and ``fitted_sha256`` the SHA-256 of the
    data that fit was made on.
    """

    label: str
    model: models.Model
    values: dict
    source: str
    free_parameters: int | None = None
    fitted_sha256: str | None = None


@dataclass(frozen=True, eq=False)
class Evaluated:
    """One parameter set assessed on the data: what the comparison figure and the
    tables read (``model`` is the row label, ``model_name`` the model's name)."""

    model: str
    model_name: str
    dof: int
    frequency_hz: np.ndarray
    curves: tuple[Curve, ...]
    goodness: tuple[GoodnessOfFit, ...]
    criteria: InformationCriteria
    values: dict
    source: str


@dataclass(frozen=True, eq=False)
class Evaluation:
    """Given parameter sets assessed on one dataset, and the table that ranks them
    (the columns of :class:`~seatfit.fitting.Ranking`'s table)."""

    dataset: dict
    criterion: str
    responses: tuple[str, ...]
    rows: tuple[dict, ...]
    results: dict[str, Evaluated]
    versions: dict[str, str]

    def table(self):
        """The table as a pandas DataFrame, ordered by rank."""
        import pandas as pd

        return pd.DataFrame(list(self.rows), columns=list(COLUMNS)).sort_values("rank")

    def to_dict(self) -> dict:
        return {
            "schema": SCHEMA,
            "schema_version": SCHEMA_VERSION,
            "dataset": self.dataset,
            "criterion": self.criterion,
            "responses": list(self.responses),
            "rows": list(self.rows),
            "parameter_sets": {
                label: {
                    "model": r.model_name,
                    "source": r.source,
                    "values": r.values,
                    "goodness": [g.to_dict() for g in r.goodness],
                    "criteria": r.criteria.to_dict(),
                }
                for label, r in self.results.items()
            },
            "versions": self.versions,
        }

    def save(self, path) -> Path:
        """``evaluation.json`` (full precision; atomic write)."""
        return write_text(path, json.dumps(json_ready(self.to_dict()), indent=1) + "\n")


def parameter_set(spec, *, overrides: dict | None = None, total_mass_kg=None) -> ParameterSet:
    """A :class:`ParameterSet` from ``MODEL``, ``MODEL:PRESET`` (bundled name or
    ``.toml`` path), a :class:`FitResult` or the path of a ``fit.json``."""
    if isinstance(spec, ParameterSet):
        return spec
    if isinstance(spec, FitResult) or str(spec).endswith(".json"):
        result = spec if isinstance(spec, FitResult) else FitResult.load(spec)
        model = (
            models.load(result.model)
            if result.model in models.available()
            else models.load(result.model_path)
        )
        where = "" if isinstance(spec, FitResult) else f" {spec}"
        return ParameterSet(
            label=f"{result.model} (fit of '{result.dataset.get('name', '')}')",
            model=model,
            values=model.parameters(None, overrides={**result.values, **(overrides or {})}),
            source=f"fit{where} of {result.model} on dataset '{result.dataset.get('name', '')}'",
            free_parameters=len(result.free_names),
            fitted_sha256=result.dataset.get("sha256"),
        )
    text = str(spec)
    name, _, preset = text.rpartition(":") if _has_preset(text) else (text, "", "")
    model = resolve_model(name)
    values = model.parameters(preset or None, total_mass_kg=total_mass_kg, overrides=overrides)
    where = f"preset '{preset}'" if preset else "default parameter set"
    if preset and preset in model.presets:
        where += f" ({model.presets[preset].source})"
    changed = f", with {', '.join(sorted(overrides))} set" if overrides else ""
    return ParameterSet(
        label=text if not overrides else f"{text} (set)",
        model=model,
        values=values,
        source=f"{model.name} {where}{changed}",
    )


def _has_preset(text: str) -> bool:
    """``MODEL:PRESET``, not a Windows drive letter (``C:\\...``)."""
    head, sep, tail = text.rpartition(":")
    return bool(sep and head and tail and len(head) > 1 and "/" not in tail and "\\" not in tail)


def evaluate(
    dataset,
    parameter_sets,
    *,
    responses=("stht",),
    criterion: str = "aicc",
    fmin_hz: float | None = None,
    fmax_hz: float | None = None,
) -> Evaluation:
    """Goodness of fit and criteria of each of ``parameter_sets`` on ``dataset``.

    ``dataset``: a Dataset, file path or bundled name; ``parameter_sets``: items for
    :func:`parameter_set` (``"4dof"``, ``"4dof:wan_schimmels_1995"``, a FitResult, a
    ``fit.json`` path) or :class:`ParameterSet` objects. ``responses`` and the band are
    as in :func:`~seatfit.fitting.fit`; ``criterion`` orders the rows (``aicc``,
    ``aic``, ``bic`` or ``fit``). Nothing is fitted.
    """
    if criterion not in CRITERIA or criterion == "holdout":
        raise FitError(
            f"unknown criterion '{criterion}' for an evaluation",
            fix="use aicc, aic, bic or fit (the hold-out error needs refits: seatfit rank)",
        )
    dataset = datasets.resolve(dataset)
    sets = [parameter_set(p) for p in parameter_sets]
    if not sets:
        raise FitError(
            "no parameter set to evaluate", fix="name a MODEL[:PRESET], a FitResult or a fit.json"
        )
    labels = [s.label for s in sets]
    for label in labels:
        if labels.count(label) > 1:
            raise FitError(f"parameter set '{label}' is given twice", fix="list each once")
    results = {}
    info = None
    for s in sets:
        problem = build_problem(
            s.model,
            dataset,
            responses=tuple(responses),
            start=s.values,
            fmin_hz=fmin_hz,
            fmax_hz=fmax_hz,
        )
        theta = np.array([s.values[n] for n in s.model.parameter_names], dtype=np.float64)
        own_fit = s.free_parameters is not None and s.fitted_sha256 == problem.data_sha256
        k = s.free_parameters if own_fit else 0
        curves, goodness, criteria = assess(problem, theta, problem.data_residual(theta), k)
        results[s.label] = Evaluated(
            model=s.label,
            model_name=s.model.name,
            dof=s.model.dof,
            frequency_hz=np.asarray(problem.frequency_hz),
            curves=curves,
            goodness=goodness,
            criteria=criteria,
            values={n: float(v) for n, v in zip(s.model.parameter_names, theta, strict=True)},
            source=s.source + ("" if own_fit or s.free_parameters is None else "; other data"),
        )
        info = info or {
            "name": dataset.metadata.name,
            "sha256": problem.data_sha256,
            "path": dataset.path,
            "synthetic": bool(dataset.metadata.synthetic),
            "source": dataset.metadata.source,
        }
    return Evaluation(
        dataset=info,
        criterion=criterion,
        responses=tuple(responses),
        rows=_rows(results, criterion),
        results=results,
        versions=package_versions(),
    )


def _rows(results: dict[str, Evaluated], criterion: str) -> tuple[dict, ...]:
    rows = [
        table_row(label, r.dof, r.goodness[0], r.criteria, None, "-", "-")
        for label, r in results.items()
    ]
    return ranked(rows, criterion)
