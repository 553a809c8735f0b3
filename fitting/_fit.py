"""``fit``: the default protocol for one model order on one dataset.

1. Build the problem (``_problem.py``): residuals, weights, free parameters, bounds.
2. Global search (``_search.py``): multistart in rounds of ``starts`` runs from a
   seeded design, the best end points polished (secant-model, then Newton steps),
   until independent runs confirm the best cost or the budget is spent; the best run
   is kept.
3. Uncertainty from the Jacobian at the optimum, identifiability from its singular
   values, goodness of fit per response and information criteria.
4. Optionally a residual-resampling bootstrap, seeded, refitted from the optimum.
"""

from __future__ import annotations

import functools
import math
from dataclasses import replace

import numpy as np

from seatfit import datasets, models
from seatfit._errors import FitError
from seatfit.fitting._assess import assess
from seatfit.fitting._helpers import check_workers, helpers_for
from seatfit.fitting._identifiability import analyse, internal_covariance
from seatfit.fitting._levenberg_marquardt import LMOptions
from seatfit.fitting._mappings import release_if_crowded
from seatfit.fitting._minimize import check_method, minimize
from seatfit.fitting._problem import Problem, build_problem
from seatfit.fitting._search import (
    BEST_RTOL,
    REQUIRED_CONFIRMATIONS,
    check_budget,
    check_seconds,
    search,
)
from seatfit.fitting._versions import package_versions
from seatfit.results import SPAN_FACTOR, Bootstrap, Estimate, FitResult, Multistart, _status

#: The protocol's stopping rules. Looser than the engine's defaults (tuned for the
#: NIST reference problems): seat data carry percent-level noise, so a relative cost
#: change of 1e-10 is far below anything the data can tell, and most of a multistart's
#: time would otherwise go to starts crawling along flat valleys.
PROTOCOL_OPTIONS = LMOptions(max_iterations=400, ftol=1e-10, xtol=1e-10, gtol=1e-10)
#: The search's runs: the protocol's rules, at most 100 iterations each. On curves that
#: no model fits exactly nearly every run of the larger models crawls to any cap tried
#: (design, hop and crossover runs alike), so the cap sets a run's cost rather than its
#: convergence; the polish (``_search.py``, 5.) takes the lowest end points of every
#: round the rest of the way, so short runs lose little of what a run finds and buy
#: more rounds of the search (:data:`BUDGET_ROUNDS`; measured against 400 in
#: ``docs/search-history.md``). A bootstrap replicate is one local fit from the optimum,
#: without the polish, so it keeps :data:`PROTOCOL_OPTIONS`.
SEARCH_OPTIONS = replace(PROTOCOL_OPTIONS, max_iterations=100)
#: The protocol's local method (``_minimize.METHODS``): Levenberg-Marquardt. The
#: ``secant`` method reaches some of the lowest optima more often and others less
#: often; neither wins on every bundled curve (``docs/search-history.md``).
PROTOCOL_METHOD = "lm"

#: Default budget of the search, in rounds of ``starts`` runs: a fit stops
#: earlier once the best cost is confirmed (``_search.py``). An epoch of the search (a
#: design round and the hop rounds that lower its best) usually takes a few rounds, so
#: this allows several epochs: independent chances at the lowest optimum, which a
#: single epoch often misses for the larger models (hit rates in ``docs/benchmarks.md``).
#: The short runs of :data:`SEARCH_OPTIONS` keep a round cheap enough for this many.
BUDGET_ROUNDS = 24


def default_budget(starts: int) -> int:
    """Runs a search may make by default (design, hops and crossovers):
    :data:`BUDGET_ROUNDS` rounds, except for ``starts=1``, which asks for one local fit
    from the starting set."""
    return BUDGET_ROUNDS * int(starts) if int(starts) > 1 else 1


def search_budget(starts: int, budget, budget_s=None) -> tuple[int | None, float | None]:
    """The search's budget in runs and in seconds, checked (a user mistake is a
    FitError): ``budget`` None is :func:`default_budget`, unless a time budget
    ``budget_s`` is given, which then limits the search alone (no limit on runs);
    given both, the search stops at whichever is spent first."""
    budget_s = check_seconds(budget_s)
    if budget_s is not None and int(check_budget(starts, None)) < 2:
        raise FitError(
            "budget_s needs at least 2 starts per round: `starts` 1 is one local fit",
            fix="give more starts, or no time budget",
        )
    if budget is None and budget_s is not None:
        return None, budget_s
    return check_budget(starts, default_budget(starts) if budget is None else budget), budget_s


def check_bootstrap(bootstrap: int) -> int:
    """The number of bootstrap replicates; a negative one is a FitError."""
    if int(bootstrap) < 0:
        raise FitError(f"bootstrap must be a non-negative count, got {bootstrap}")
    return int(bootstrap)


#: The versions cannot change within a process, and looking them up reads package
#: metadata from disk: once per process, not once per fit.
_process_versions = functools.cache(package_versions)


def resolve_model(model) -> models.Model:
    return model if isinstance(model, models.Model) else models.load(model)


def fit(
    model,
    dataset,
    *,
    responses=("stht",),
    starts: int = 64,
    budget: int | None = None,
    budget_s: float | None = None,
    seed: int = 0,
    method: str = PROTOCOL_METHOD,
    preset: str | None = None,
    start: dict | None = None,
    refine: float | None = None,
    free=None,
    fix=None,
    total_mass_kg: float | None = None,
    fmin_hz: float | None = None,
    fmax_hz: float | None = None,
    bootstrap: int = 0,
    options=None,
    workers: int = 1,
    progress=None,
) -> FitResult:
    """Fit ``model`` (name, path or Model) to ``dataset`` (Dataset, path or bundled name).

    ``responses`` are dataset keys (``stht``, ``tr_<segment>``, ``apparent_mass``,
    ``impedance``, or ``<key>_phase``); ``free``/``fix`` are lists of name globs;
    ``starts`` is the number of runs per search round (design, hops and crossovers) and
    ``budget`` the most runs in all before the search gives up confirming the best cost (default
    :func:`default_budget`; ``budget=starts``: one round; the series swaps and bound flips
    of the best end point run after it, outside the budget, unless it is 1); ``budget_s``
    a time budget in seconds instead or as well (:func:`search_budget`; the search
    stops after the round in which it runs out, and the budget of the runs it made,
    ``multistart.budgeted_runs``, repeats it exactly); ``start`` (SI values by
    name) overrides the starting set (``preset`` or the default set); ``refine`` is
    the SD (log units) of a Gaussian prior around it; ``bootstrap`` the number of
    residual-resampling replicates; ``workers`` the processes that share each search
    round's runs (``_helpers.py``: the result is the same for any number, each helper
    costs a few seconds to start); ``progress(stage, done, total)`` is called after
    each search round (stage: the round and the best cost so far; done/total: runs of
    the budget) and as bootstrap replicates (``"bootstrap"``) finish.
    """
    check_method(method)
    model = resolve_model(model)
    dataset = datasets.resolve(dataset)
    problem = build_problem(
        model,
        dataset,
        responses=tuple(responses),
        preset=preset,
        start=start,
        refine=refine,
        free=free,
        fix=fix,
        total_mass_kg=total_mass_kg,
        fmin_hz=fmin_hz,
        fmax_hz=fmax_hz,
    )
    budget, budget_s = search_budget(starts, budget, budget_s)
    check_bootstrap(bootstrap)
    workers = check_workers(workers)
    dataset_info = dataset_record(dataset, problem)
    return fit_problem(
        problem,
        starts=int(starts),
        budget=budget,
        budget_s=budget_s,
        seed=int(seed),
        method=method,
        bootstrap=int(bootstrap),
        options=options,
        dataset_info=dataset_info,
        run_info={"preset": preset, "refine": refine, "total_mass_kg": total_mass_kg},
        progress=progress,
        workers=workers,
    )


def dataset_record(dataset: datasets.Dataset, problem: Problem) -> dict:
    """The ``dataset`` entry of a fit: name, SHA-256 of the data fitted, path, origin."""
    meta = dataset.metadata
    return {
        "name": meta.name,
        "sha256": problem.data_sha256,
        "path": dataset.path,
        "synthetic": bool(meta.synthetic),
        "source": meta.source,
    }


def _converged_at_best(runs) -> bool:
    return bool(np.any(_converged_runs_at_best(runs)))


def _converged_runs_at_best(runs) -> np.ndarray:
    cost = np.where(np.isfinite(runs.cost), runs.cost, np.inf)
    converged = np.isin(runs.status, _status.CONVERGED)
    return converged & (cost <= cost.min() * (1 + BEST_RTOL))


def _best_message(runs) -> str:
    """The status of a converged run at the best cost, else of the best run."""
    at_best = np.flatnonzero(_converged_runs_at_best(runs))
    cost = np.where(np.isfinite(runs.cost), runs.cost, np.inf)
    index = int(at_best[0]) if at_best.size else int(np.argmin(cost))
    return f"{_status.status_message(int(runs.status[index]))} (start {index})"


def fit_problem(
    problem: Problem,
    *,
    starts: int,
    seed: int,
    method: str,
    bootstrap: int,
    options,
    dataset_info: dict,
    run_info: dict,
    budget: int | None = None,
    budget_s: float | None = None,
    extra=None,
    progress=None,
    required: int = REQUIRED_CONFIRMATIONS,
    polish_swaps: bool = True,
    workers: int = 1,
) -> FitResult:
    """Solve a built :class:`Problem` by the search (``_search.py``) and assemble its
    :class:`FitResult`; ``budget`` (runs in all, default ``starts``: one round; with a
    time budget ``budget_s`` in seconds, None is no limit on runs), ``extra``
    (physical start values whose lineages are not independent confirmation; an epoch
    that reaches the best by them alone is one path), ``required``
    (the independent paths that confirm the best and end the search) and
    ``polish_swaps`` (the swap rounds' points polished straight from where they start as
    well as run by the method with the lowest few polished, or by the method only) go
    to it; ``workers`` processes share each round's runs (``_helpers.py``), which
    changes no result.

    ``options`` defaults to :data:`SEARCH_OPTIONS` for the search's runs and to
    :data:`PROTOCOL_OPTIONS` for the bootstrap's refits. The fit succeeds when some run
    that converged (by ftol, xtol or gtol) reaches the best cost within
    :data:`BEST_RTOL`.
    """
    release_if_crowded()
    search_options = options or SEARCH_OPTIONS
    budget_s = check_seconds(budget_s)
    if budget is not None or budget_s is None:
        budget = check_budget(starts, budget)
    with helpers_for(problem, method, search_options, seed, workers, starts) as helpers:
        solution, record = search(
            problem,
            starts=starts,
            budget=budget,
            seconds=budget_s,
            seed=seed,
            method=method,
            options=search_options,
            extra=extra,
            progress=progress,
            required=required,
            polish_swaps=polish_swaps,
            helpers=helpers,
        )
    params = problem.parameters
    free = list(params.free_names)
    theta = np.array([solution.values[n] for n in params.names])
    n_points, k = problem.points, len(free)
    data_residual = np.asarray(solution.residual)[:n_points]
    rss = float(data_residual @ data_residual)
    dof = n_points - k
    sigma2 = rss / dof if dof > 0 else math.inf
    jacobian = np.asarray(solution.jacobian)
    cov = internal_covariance(jacobian, sigma2)
    se_internal = np.sqrt(np.diag(cov))
    # scipy.stats takes a second to import: imported here, not at the top, so that a
    # command stopped by a bad input does not wait for it.
    import scipy.stats

    t = float(scipy.stats.t.ppf(0.975, max(dof, 1)))

    estimates = _estimates(params, solution, se_internal, t, sigma2)
    scale_names = tuple(n for n in free if n[0] in "mkc")
    all_scale_free = len(scale_names) == len(params.names)
    identifiability = analyse(
        jacobian[:n_points],
        free,
        sigma2,
        tuple(e.name for e in estimates if e.flagged),
        mass_scale_names=tuple(free) if all_scale_free else (),
    )
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = cov / np.outer(se_internal, se_internal)
    curves, goodness, criteria = assess(problem, theta, data_residual, k)
    runs = solution.runs
    best = int(np.argmin(np.where(np.isfinite(runs.cost), runs.cost, np.inf)))
    best_cost = float(runs.cost[best])
    boot = (
        run_bootstrap(
            problem, solution, bootstrap, seed, method, options or PROTOCOL_OPTIONS, progress
        )
        if bootstrap > 0
        else None
    )
    return FitResult(
        model=problem.model.name,
        model_path=problem.model.path,
        dof=problem.model.dof,
        segments=problem.model.segments,
        dataset=dataset_info,
        responses=tuple(t.key for t in problem.targets),
        frequency_hz=np.asarray(problem.frequency_hz),
        method=method,
        seed=seed,
        starts=starts,
        preset=run_info["preset"],
        refine=run_info["refine"],
        total_mass_kg=run_info["total_mass_kg"],
        estimates=tuple(estimates),
        free_names=tuple(free),
        correlation=correlation,
        goodness=goodness,
        criteria=criteria,
        identifiability=identifiability,
        multistart=Multistart(
            cost=np.asarray(runs.cost, float),
            status=np.asarray(runs.status, int),
            iterations=np.asarray(runs.iterations, int),
            final=np.asarray(runs.final, float),
            messages={int(s): runs.message(int(s)) for s in np.unique(runs.status)},
            best_index=best,
            fraction_at_best=float(np.mean(runs.cost <= best_cost * (1 + BEST_RTOL) + 1e-300)),
            rtol=BEST_RTOL,
            origin=record.origin,
            root=record.root,
            round=record.round,
            polished=record.polished,
            confirmations=record.confirmations,
            required=record.required,
            budget=record.budget,
            rounds=record.rounds,
            budget_s=record.seconds,
            timed_out=record.timed_out,
        ),
        curves=curves,
        success=_converged_at_best(solution.runs),
        message=_best_message(solution.runs),
        versions=dict(_process_versions()),
        bootstrap=boot,
    )


def profile_delta_chi2() -> float:
    """Likelihood-ratio threshold of a 95 % profile interval for one parameter, in units
    of the residual variance (the chi-square quantile 0.95 with 1 degree of freedom): a
    run ending within it of the best cost has a value of every parameter inside that
    parameter's profile interval."""
    import scipy.stats  # here, not at the top: see fit_problem

    return float(scipy.stats.chi2.ppf(0.95, 1))


def _estimates(params, solution, se_internal, t: float, sigma2: float):
    """Every parameter's estimate and 95 % interval.

    The linearised interval is widened to the union of intervals of the same width
    around every multistart run that ended within :func:`profile_delta_chi2` * sigma2
    of the best cost: such runs are other points inside the profile-likelihood region
    (distinct optima or a flat valley), which the local Jacobian cannot see. A widened
    interval is marked ``ambiguous``.
    """
    free = list(params.free_names)
    runs = solution.runs
    near = np.isfinite(runs.cost) & (runs.cost <= solution.cost + profile_delta_chi2() * sigma2)
    estimates = []
    for p in params:
        value = float(solution.values[p.name])
        if p.name not in free:
            estimates.append(
                Estimate(
                    name=p.name,
                    unit=p.unit,
                    value=value,
                    vary=False,
                    stderr=0.0,
                    lower95=value,
                    upper95=value,
                    bound_lower=float(p.lower),
                    bound_upper=float(p.upper),
                    flagged=False,
                    at_bound=False,
                    ambiguous=False,
                )
            )
            continue
        j = free.index(p.name)
        se = se_internal[j]
        if p.transform == "log":
            stderr = value * se
            # np.exp: a huge but finite stderr gives an infinite bound, not an error.
            with np.errstate(over="ignore"):
                lo, hi = value * float(np.exp(-t * se)), value * float(np.exp(t * se))
        else:
            stderr, lo, hi = se, value - t * se, value + t * se
        others = runs.final[near, j]
        ambiguous = bool(others.size and (others.min() < lo or others.max() > hi))
        if ambiguous:
            # Union of intervals of the same width around every such run: the local
            # curvature there is not known, the best run's is the stand-in.
            if p.transform == "log":
                lo = min(lo, float(others.min()) * lo / value)
                hi = max(hi, float(others.max()) * hi / value)
            else:
                lo, hi = (
                    min(lo, float(others.min()) - (value - lo)),
                    max(hi, float(others.max()) + (hi - value)),
                )
        # The flag judges the final interval: its span as a factor (log parameters)
        # or relative to the value.
        span = hi / lo if p.transform == "log" and lo > 0 else math.inf
        if p.transform != "log":
            span = math.exp((hi - lo) / abs(value)) if value else math.inf
        width = p.upper - p.lower
        at_bound = bool(
            min(value - p.lower, p.upper - value)
            <= 1e-6 * (width if math.isfinite(width) else abs(value))
        )
        estimates.append(
            Estimate(
                name=p.name,
                unit=p.unit,
                value=value,
                vary=True,
                stderr=float(stderr),
                lower95=float(lo),
                upper95=float(hi),
                bound_lower=float(p.lower),
                bound_upper=float(p.upper),
                flagged=bool(span > SPAN_FACTOR),
                at_bound=at_bound,
                ambiguous=ambiguous,
            )
        )
    return estimates


def run_bootstrap(
    problem: Problem, solution, replicates: int, seed: int, method, options, progress=None
):
    """Residual resampling: refit ``replicates`` synthetic data sets from the optimum.

    Each replicate's data are the fitted curve plus the weighted residuals of the fit
    resampled with replacement within each response (seeded by ``seed``), converted
    back to data units by the weights. Percentile 95 % intervals of the free parameters.
    """
    rng = np.random.default_rng(seed)
    freq, data, weight, centre, prior_sd = problem.residual_args
    n = problem.points
    residual = np.asarray(solution.residual)[:n]
    fitted = data + residual / weight
    free = list(problem.parameters.free_names)
    best = np.array([[solution.values[p] for p in free]])
    offsets = np.cumsum([0] + [t.data.size for t in problem.targets])
    finals, converged = [], 0
    for _ in range(replicates):
        resampled = np.concatenate(
            [
                rng.choice(residual[a:b], size=b - a, replace=True)
                for a, b in zip(offsets[:-1], offsets[1:], strict=True)
            ]
        )
        replicate = minimize(
            problem.residual_function,
            problem.parameters,
            method=method,
            starts=best,
            options=options,
            args=(freq, fitted - resampled / weight, weight, centre, prior_sd),
            seed=seed,
        )
        converged += bool(replicate.success)
        finals.append([replicate.values[p] for p in free])
        if progress is not None:
            progress("bootstrap", len(finals), replicates)
    finals = np.asarray(finals)
    return Bootstrap(
        replicates=replicates,
        seed=seed,
        converged_fraction=converged / replicates,
        intervals={
            p: (float(np.percentile(finals[:, i], 2.5)), float(np.percentile(finals[:, i], 97.5)))
            for i, p in enumerate(free)
        },
    )
