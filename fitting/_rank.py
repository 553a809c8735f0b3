"""Ranking model orders on one dataset with one protocol.

Every model is fitted with the default protocol (``_fit.py``) and the same options.
Measures that reward extra parameters (fit %, R^2) are reported beside ones that do
not: AIC, AICc, BIC and a hold-out error.

Hold-out error (``holdout_bands`` of 0: none, and no refits): the frequencies are cut
into ``holdout_bands`` contiguous bands of
(nearly) equal size. For each band the model is refitted with that band's weights set
to zero (so the compiled residual is reused), from one round of the start design plus
the full fit's :data:`HOLDOUT_OPTIMA` lowest distinct optima, and predicts the band.
A refit's swaps and flips run by the method only, and its swap round polishes their
lowest end points only, as its other round does (the full fit also polishes every one
straight from the exchanged point, ``_search.py``, 7.): the full fit's optima it
starts from went through the full fit's swap rounds already, and with a band's weights
at zero the swaps' polishes crawl along the directions that band determined, for most
of a ranking's time when a round has few starts. The hold-out error is the RMS of the
weighted prediction residuals over all held-out points (in units of the data's
standard deviation when the data give one).

Why the full fit's optima: a refit is only as good as its optimizer, and the hold-out
error of the larger models depends on which optimum of the training problem a refit
ends at. Against a full search per band (``docs/ranking.md``), one round of the design
alone reached that band's training optimum in 2 of 10 bands (7dof and 11dof on the demo
curve), with the full fit's optima as extra starts in 6 of 10, for 8 more runs per
refit. The worry that such starts carry the held-out band's information into the refit
and so bias the error low did not show: the error did not fall (7dof 0.575 against
0.567, 11dof 0.8505 against 0.8504); it rose with the full searches' lower training
optima (1.089 and 0.945), which predict the held-out bands worse.

Akaike weights ``exp(-delta_i / 2) / sum_j exp(-delta_j / 2)`` use the AICc
differences to the best model, whatever the ranking criterion.
"""

from __future__ import annotations

import math
from dataclasses import replace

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
from seatfit.fitting._minimize import check_method
from seatfit.fitting._nesting import containment, nested_starts
from seatfit.fitting._problem import build_problem
from seatfit.fitting._versions import package_versions
from seatfit.fitting._workers import map_in_processes
from seatfit.results import FitResult, Ranking

CRITERIA = {"aicc": True, "aic": True, "bic": True, "holdout": True, "fit": False}
CRITERION_COLUMN = {
    "aicc": "aicc",
    "aic": "aic",
    "bic": "bic",
    "holdout": "holdout_error",
    "fit": "fit_percent",
}
DEFAULT_MODELS = ("2dof", "4dof", "7dof", "11dof")
#: Distinct optima of a contained lower model that start a higher model's search.
NESTED_OPTIMA = 4
#: Distinct optima of the full fit that start each hold-out refit (beside one round of
#: the design).
HOLDOUT_OPTIMA = 8


def rank(
    dataset,
    *,
    models=DEFAULT_MODELS,
    criterion: str = "aicc",
    responses=("stht",),
    starts: int = 64,
    budget: int | None = None,
    budget_s: float | None = None,
    seed: int = 0,
    holdout_bands: int = 5,
    method: str = PROTOCOL_METHOD,
    workers: int = 1,
    **protocol,
) -> Ranking:
    """Fit every model in ``models`` to ``dataset`` and rank them by ``criterion``.

    ``criterion`` is one of ``aicc`` (default), ``aic``, ``bic``, ``holdout``, ``fit``;
    ``protocol`` passes options of :func:`seatfit.fitting.fit` (``preset``,
    ``refine``, ``free``, ``fix``, ``total_mass_kg``, ``fmin_hz``, ``fmax_hz``);
    ``budget`` and ``budget_s`` (seconds) are each model's full fit's, as in ``fit``
    (the hold-out refits run one round each).
    ``workers > 1`` fits the models in that many spawned processes (``_workers.py``),
    with the same results as one process.
    """
    check_method(method)
    if criterion not in CRITERIA:
        raise FitError(f"unknown criterion '{criterion}'", fix=f"use one of: {', '.join(CRITERIA)}")
    if isinstance(holdout_bands, bool) or int(holdout_bands) < 0 or int(holdout_bands) == 1:
        raise FitError(
            f"holdout_bands must be 0 (no hold-out error) or at least 2 bands, got {holdout_bands}"
        )
    if criterion == "holdout" and not holdout_bands:
        raise FitError(
            "the holdout criterion needs a hold-out error",
            fix="give `holdout_bands` of at least 2",
        )
    if int(workers) < 1:
        raise FitError(f"workers must be at least 1, got {workers}")
    dataset = datasets.resolve(dataset)
    models = [resolve_model(name) for name in models]
    budget = search_budget(starts, budget, budget_s)
    task = (dataset, tuple(responses), protocol, starts, seed, method, holdout_bands, budget)
    done: dict[str, tuple[FitResult, float | None]] = {}
    # In stages: a model contained in another (``_nesting.py``) is fitted before it,
    # so that its optima can start the larger model's search.
    remaining = list(models)
    while remaining:
        ready = [
            m for m in remaining if not any(o is not m and containment(o, m) for o in remaining)
        ]
        # Largest model first, so that the small ones fill in behind it on other workers.
        schedule = sorted(ready, key=lambda m: -m.dof)
        tasks = [
            (m, *task, tuple((o, done[o.name][0]) for o in models if o.name in done))
            for m in schedule
        ]
        outcomes = map_in_processes(fit_and_hold_out, tasks, workers)
        done.update({m.name: out for m, out in zip(schedule, outcomes, strict=True)})
        remaining = [m for m in remaining if m.name not in done]
    results = {m.name: done[m.name][0] for m in models}
    holdout = {m.name: done[m.name][1] for m in models}
    rows = _rows(results, holdout, criterion)
    meta = dataset.metadata
    info = next(iter(results.values())).dataset if results else None
    return Ranking(
        # The fits' dataset record, plus how the data were made (for the report).
        dataset={**info, "truth": meta.truth, "history": list(dataset.history)} if info else {},
        criterion=criterion,
        responses=tuple(responses),
        holdout_bands=holdout_bands,
        seed=seed,
        starts=starts,
        rows=rows,
        results=results,
        versions=package_versions(),
    )


def fit_and_hold_out(
    model, dataset, responses, protocol, starts, seed, method, holdout_bands, budget, lower=()
) -> tuple[FitResult, float | None]:
    """One model's fit and hold-out error (None with no bands), as :func:`rank` does it
    (a worker's task).

    ``budget``: the full fit's budget in runs and seconds (:func:`search_budget`).
    ``lower``: (model, FitResult) pairs of fits already made; the optima of those
    ``model`` contains start its full fit as extra starts (``_nesting.py``). The
    hold-out refits make one round of the design plus the full fit's distinct optima
    (module).
    """
    problem = build_problem(model, dataset, responses=responses, **protocol)
    extra = [
        nested_starts(result, other, model, problem.parameters, NESTED_OPTIMA)
        for other, result in lower
        if containment(other, model)
    ]
    info = dataset_record(dataset, problem)
    run_info = {k: protocol.get(k) for k in ("preset", "refine", "total_mass_kg")}
    common = dict(
        starts=starts,
        seed=seed,
        method=method,
        options=None,
        dataset_info=info,
        run_info=run_info,
    )
    result = fit_problem(
        problem,
        bootstrap=0,
        budget=budget[0],
        budget_s=budget[1],
        extra=np.vstack(extra) if extra else None,
        **common,
    )
    if not holdout_bands:
        return result, None
    optima = result.multistart.optima(HOLDOUT_OPTIMA)
    starts_of_refits = np.array([result.multistart.final[o["index"]] for o in optima])
    return result, holdout_error(problem, holdout_bands, common, starts_of_refits)


def holdout_error(problem, bands: int, common: dict, extra=None) -> float:
    """RMS weighted prediction error over ``bands`` held-out frequency bands; each
    band's refit runs one round of the design, plus ``extra`` (E, n_free) physical
    starts (the full fit's optima)."""
    f = problem.frequency_hz
    edges = np.linspace(0, f.size, bands + 1).round().astype(int)
    errors = []
    for a, b in zip(edges[:-1], edges[1:], strict=True):
        held = np.zeros(f.size, bool)
        held[a:b] = True
        train = replace(
            problem,
            targets=tuple(
                replace(t, weight=np.where(held, 0.0, t.weight)) for t in problem.targets
            ),
        )
        fold = fit_problem(train, bootstrap=0, extra=extra, polish_swaps=False, **common)
        theta = np.array([fold.values[n] for n in problem.parameters.names])
        curves = problem.predict(theta)
        for t in problem.targets:
            diff = np.asarray(curves[t.key]) - t.data
            if t.quantity == "phase":
                diff = (diff + 180.0) % 360.0 - 180.0
            errors.append((diff * t.weight)[held])
    errors = np.concatenate(errors)
    return float(np.sqrt(np.mean(errors**2)))


def table_row(
    name: str, dof: int, goodness, criteria, holdout, identifiability: str, confirmed: str
) -> dict:
    """One row of the table (every column but the rank and the Akaike columns), from
    the first response's goodness of fit and the information criteria."""
    g, c = goodness, criteria
    return {
        "model": name,
        "dof": dof,
        "free_parameters": c.free_parameters,
        "fit_percent": g.fit_percent,
        "r_squared": g.r_squared,
        "rmse": g.rmse,
        "max_error": g.max_error,
        "aic": c.aic,
        "aicc": c.aicc,
        "bic": c.bic,
        "holdout_error": holdout,
        "peak_frequency_data_hz": g.peak_frequency_data_hz,
        "peak_frequency_model_hz": g.peak_frequency_model_hz,
        "peak_value_data": g.peak_value_data,
        "peak_value_model": g.peak_value_model,
        "identifiability": identifiability,
        "confirmed": confirmed,
    }


def ranked(rows: list[dict], criterion: str) -> tuple[dict, ...]:
    """``rows`` with ``rank`` by ``criterion``, ``delta_aicc`` and ``akaike_weight``,
    sorted by rank."""
    column = CRITERION_COLUMN[criterion]
    lower_is_better = CRITERIA[criterion]
    keys = [row[column] if lower_is_better else -row[column] for row in rows]
    order = np.argsort(keys, kind="stable")
    for position, i in enumerate(order, start=1):
        rows[i]["rank"] = position
    best_aicc = min(row["aicc"] for row in rows)
    likelihoods = [math.exp(-(row["aicc"] - best_aicc) / 2) for row in rows]
    for row, lk in zip(rows, likelihoods, strict=True):
        row["delta_aicc"] = float(row["aicc"] - best_aicc)
        row["akaike_weight"] = lk / sum(likelihoods)
    return tuple(sorted(rows, key=lambda row: row["rank"]))


def _rows(results: dict[str, FitResult], holdout: dict[str, float], criterion: str):
    rows = [
        table_row(
            name,
            r.dof,
            r.goodness[0],
            r.criteria,
            holdout[name],
            f"{r.identifiability.rank}/{r.identifiability.free_parameters}",
            r.multistart.confirmation_text,
        )
        for name, r in results.items()
    ]
    return ranked(rows, criterion)
