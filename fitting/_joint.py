"""``joint_fit``: one model fitted to several datasets at once, some parameters shared.

For example one subject measured at three vibration magnitudes: the masses are the
same person's (``shared=["m_*"]``), the stiffnesses and dampers may change with the
magnitude. Each dataset gets the default protocol's problem (``_problem.py``, same
options); the joint parameter vector holds every shared parameter once and every
other parameter once per dataset, named ``<name>[<dataset>]``; the joint residual is
the datasets' residuals one after the other, so the joint cost is the sum of the
datasets' costs. The joint problem is solved by the same protocol as a single fit
(:func:`~seatfit.fitting._fit.fit_problem`: multistart, uncertainty,
identifiability, goodness of fit per curve, here per dataset's curve
``<key>[<dataset>]``), and the result is a :class:`~seatfit.fitting.FitResult` whose
``extra["joint"]`` holds:

- ``shared``: the shared parameter names; ``datasets``: per dataset its label, name,
  SHA-256, points, free parameters that act on it (shared + its own), RSS, AIC, AICc,
  BIC (:func:`~seatfit.fitting.information_criteria` on its residuals alone);
- the joint criteria are the result's ``criteria`` (all points, all free parameters).

Compare with separate fits by :func:`separate_criteria`: the criteria of the separate
fits taken together (their RSS summed, their free parameters counted).

Limits: the datasets must share one frequency grid (after ``fmin_hz``/``fmax_hz``),
and ``refine`` (a prior) and the bootstrap are not offered for joint fits; the start
design is the box's (Sobol) alone (:class:`ModelView`).
"""

from __future__ import annotations

import fnmatch
import hashlib
from dataclasses import dataclass, replace
from functools import cache

import jax.numpy as jnp
import numpy as np

from seatfit import datasets
from seatfit._errors import FitError
from seatfit.fitting._fit import (
    PROTOCOL_METHOD,
    dataset_record,
    fit_problem,
    resolve_model,
    search_budget,
)
from seatfit.fitting._helpers import check_workers
from seatfit.fitting._minimize import check_method
from seatfit.fitting._parameters import Parameters
from seatfit.fitting._problem import build_problem
from seatfit.results import information_criteria


@dataclass(frozen=True)
class ModelView:
    """The model as the joint problem shows it to the search: its name, file, DOF and
    segments, and no links, so that the start design is the box's (Sobol) alone: the
    design drawn from link dynamics knows the model's parameter names, not the joint
    ones (``k_seat_pelvis[mag2]``)."""

    name: str
    path: str | None
    dof: int
    segments: tuple[str, ...]
    links: tuple = ()


@dataclass(frozen=True, eq=False)
class JointProblem:
    """What :func:`fit_problem` needs of a problem, for several datasets at once."""

    model: object
    frequency_hz: np.ndarray
    targets: tuple
    parameters: Parameters
    problems: tuple
    labels: tuple[str, ...]
    index_maps: tuple[tuple[int, ...], ...]
    prior_sd: None = None

    @property
    def points(self) -> int:
        return sum(p.points for p in self.problems)

    @property
    def residual_function(self):
        return _joint_residual(tuple(p.residual_function for p in self.problems), self.index_maps)

    @property
    def residual_args(self) -> tuple:
        return tuple(p.residual_args for p in self.problems)

    def thetas(self, values) -> list[np.ndarray]:
        """Each dataset's model parameter vector from the joint values."""
        values = np.asarray(values)
        return [values[np.asarray(ix)] for ix in self.index_maps]

    def predict(self, values) -> dict:
        out = {}
        for label, problem, theta in zip(
            self.labels, self.problems, self.thetas(values), strict=True
        ):
            for key, curve in problem.predict(theta).items():
                out[f"{key}[{label}]"] = curve
        return out


@cache
def _joint_residual(functions: tuple, index_maps: tuple):
    maps = [np.asarray(ix) for ix in index_maps]

    def residual(values, *args):
        values = jnp.asarray(values)
        return jnp.concatenate(
            [fn(values[ix], *a) for fn, ix, a in zip(functions, maps, args, strict=True)]
        )

    return residual


def _shared_names(model, patterns) -> tuple[str, ...]:
    names = []
    for pattern in patterns:
        hits = [n for n in model.parameter_names if fnmatch.fnmatchcase(n, pattern)]
        if not hits:
            raise FitError(
                f"shared pattern '{pattern}' matches no parameter of model '{model.name}'",
                fix=f"its parameters are {', '.join(model.parameter_names)}; globs like 'm_*' work",
            )
        names += hits
    return tuple(n for n in model.parameter_names if n in names)


def build_joint_problem(model, datasets_, shared, *, responses=("stht",), **protocol):
    """The :class:`JointProblem` of ``model`` on ``datasets_`` (Datasets or paths) with the
    parameters matching the ``shared`` globs common to all; ``protocol`` as in
    :func:`~seatfit.fitting.build_problem` (without ``refine``)."""
    if protocol.get("refine") is not None:
        raise FitError("refine is not offered for joint fits", fix="drop `refine`")
    model = resolve_model(model)
    inputs = datasets.resolve_many(list(datasets_), strict=True)
    if len(inputs) < 2:
        raise FitError(
            f"a joint fit needs at least 2 datasets, got {len(inputs)}",
            fix="name several data files, or drop `shared` for a single fit",
        )
    if not shared:
        raise FitError(
            "several datasets but nothing shared",
            fix="say what is common with `shared` PATTERN (e.g. 'm_*'); separate fits: "
            "seatfit cohort",
        )
    shared_names = _shared_names(model, shared)
    problems = tuple(
        build_problem(model, item.dataset, responses=tuple(responses), **protocol)
        for item in inputs
    )
    labels = tuple(item.label for item in inputs)
    grid = problems[0].frequency_hz
    for label, problem in zip(labels, problems, strict=True):
        if not np.array_equal(problem.frequency_hz, grid):
            raise FitError(
                "the datasets of a joint fit must have the same frequencies",
                where=f"dataset '{label}'",
                fix="resample them to one grid (Dataset.resample) or cut with `fmin_hz`/`fmax_hz`",
            )
    joint, index_maps = [], [[] for _ in problems]
    for name in model.parameter_names:
        if name in shared_names:
            for ix in index_maps:
                ix.append(len(joint))
            joint.append(problems[0].parameters[name])
        else:
            for ix, label, problem in zip(index_maps, labels, problems, strict=True):
                ix.append(len(joint))
                joint.append(replace(problem.parameters[name], name=f"{name}[{label}]"))
    targets = tuple(
        replace(t, key=f"{t.key}[{label}]")
        for label, problem in zip(labels, problems, strict=True)
        for t in problem.targets
    )
    return JointProblem(
        model=ModelView(model.name, model.path, model.dof, tuple(model.segments)),
        frequency_hz=grid,
        targets=targets,
        parameters=Parameters(tuple(joint)),
        problems=problems,
        labels=labels,
        index_maps=tuple(tuple(ix) for ix in index_maps),
    ), inputs


def joint_fit(
    model,
    datasets_,
    *,
    shared,
    responses=("stht",),
    starts: int = 64,
    budget: int | None = None,
    budget_s: float | None = None,
    seed: int = 0,
    method: str = PROTOCOL_METHOD,
    preset: str | None = None,
    refine: float | None = None,
    free=None,
    fix=None,
    total_mass_kg: float | None = None,
    fmin_hz: float | None = None,
    fmax_hz: float | None = None,
    options=None,
    workers: int = 1,
    progress=None,
):
    """Fit ``model`` to every dataset in ``datasets_`` at once, the parameters matching
    the ``shared`` globs common to all (see the module docstring); ``starts``,
    ``budget``, ``budget_s`` and the other options as in :func:`~seatfit.fitting.fit`; returns a
    :class:`~seatfit.fitting.FitResult` with ``extra["joint"]``."""
    budget, budget_s = search_budget(starts, budget, budget_s)
    check_method(method)
    workers = check_workers(workers)
    problem, inputs = build_joint_problem(
        model,
        datasets_,
        shared,
        responses=responses,
        preset=preset,
        refine=refine,
        free=free,
        fix=fix,
        total_mass_kg=total_mass_kg,
        fmin_hz=fmin_hz,
        fmax_hz=fmax_hz,
    )
    records = [
        {"label": label, **dataset_record(item.dataset, p)}
        for label, item, p in zip(problem.labels, inputs, problem.problems, strict=True)
    ]
    digest = hashlib.sha256("".join(r["sha256"] for r in records).encode()).hexdigest()
    info = {
        "name": "joint: " + ", ".join(problem.labels),
        "sha256": digest,
        "path": None,
        "synthetic": all(r["synthetic"] for r in records),
        "source": "; ".join(dict.fromkeys(r["source"] for r in records if r["source"])),
    }
    result = fit_problem(
        problem,
        starts=int(starts),
        budget=budget,
        budget_s=budget_s,
        seed=int(seed),
        method=method,
        bootstrap=0,
        options=options,
        dataset_info=info,
        run_info={"preset": preset, "refine": None, "total_mass_kg": total_mass_kg},
        progress=progress,
        workers=workers,
    )
    shared_names = [n for n in problem.parameters.names if "[" not in n]
    return replace(
        result,
        extra={
            **result.extra,
            "joint": {
                "shared": shared_names,
                "patterns": list(shared),
                "datasets": _per_dataset(problem, result, records),
            },
        },
    )


def _per_dataset(problem: JointProblem, result, records) -> list[dict]:
    free = set(result.free_names)
    curves = {c.key: c for c in result.curves}
    out = []
    for label, p, record in zip(problem.labels, problem.problems, records, strict=True):
        residuals = []
        for t in p.targets:
            c = curves[f"{t.key}[{label}]"]
            diff = c.model - c.data
            if t.quantity == "phase":
                diff = (diff + 180.0) % 360.0 - 180.0
            residuals.append(diff * c.weight)
        r = np.concatenate(residuals)
        rss = float(r @ r)
        own = [n for n in p.parameters.free_names if n in free or f"{n}[{label}]" in free]
        criteria = information_criteria(rss, int(r.size), len(own))
        out.append({"label": label, **record, **criteria.to_dict()})
    return out


def separate_criteria(results):
    """The criteria of several separate fits (FitResults) taken as one model: their
    chi-squares summed, their points and free parameters counted."""
    rss = sum(r.criteria.chi_square for r in results)
    points = sum(r.criteria.points for r in results)
    k = sum(r.criteria.free_parameters for r in results)
    return information_criteria(rss, points, k)
