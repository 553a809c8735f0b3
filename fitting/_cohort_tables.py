"""The cohort's tables: one row per fit, population statistics, wins, errors.

All four are plain CSV (RFC 4180 quoting, ``\\n`` line ends) with full-precision
numbers (Python's shortest ``repr``, ``inf``/``nan`` for non-finite values, an empty
cell where a value does not apply), so that they read back exactly:

- ``cohort.csv``: per dataset x model (datasets in input order, models in the order
  given): ``dataset``, ``model``, ``dof``, ``success``, ``free_parameters``, ``points``,
  ``<response>_fit_percent`` and ``<response>_r_squared`` per fitted response, ``rmse``
  (first response), ``chi_square``, ``aic``, ``aicc``, ``bic``, ``delta_aicc`` and
  ``rank`` (by AICc among the models fitted to that dataset, 1 = lowest),
  ``identifiability`` (determined directions / free parameters), then for every
  parameter of every model (models in order, parameters in model order) its value
  ``<name>``, ``<name>_lower95``, ``<name>_upper95`` (SI units) and ``<name>_flags``:
  ``fixed``, ``undetermined`` (interval wider than a factor 10), ``at bound``,
  ``other optima`` joined by ``;``; empty cells for parameters the model lacks.
- ``population.csv``: per model and parameter over the datasets where the model's fit
  converged and the parameter is free and determined (not flagged): ``n``, ``mean``,
  ``sd`` (sample, ddof 1), ``cv`` (sd / mean), ``median``, ``q1``, ``q3``, ``iqr``,
  ``min``, ``max``, and ``mean_lower95``/``mean_upper95``, the 95 % interval of the
  population mean from Student's t with n - 1 degrees of freedom; the values left
  out are counted, not averaged: ``undetermined``, ``fixed``, ``unconverged``.
- ``wins.csv``: per model, ``datasets`` fitted, ``first`` (ranked first by AICc) and
  ``within_2`` (ΔAICc <= 2 from the first, the first included).
- ``errors.csv``: ``dataset``, ``model`` (empty when the dataset itself failed),
  ``stage`` (``read``, ``setup`` or ``fit``), ``source`` and the one-line ``error``.
"""

from __future__ import annotations

import math

import numpy as np

from seatfit._io import csv_text

#: Within this AICc difference of the best, a model counts in ``within_2``.
DELTA_AICC_CLOSE = 2.0
ERROR_COLUMNS = ("dataset", "model", "stage", "source", "error")
POPULATION_COLUMNS = (
    "model",
    "parameter",
    "unit",
    "n",
    "mean",
    "sd",
    "cv",
    "median",
    "q1",
    "q3",
    "iqr",
    "min",
    "max",
    "mean_lower95",
    "mean_upper95",
    "undetermined",
    "fixed",
    "unconverged",
)
WINS_COLUMNS = ("model", "datasets", "first", "within_2")


def cell(value) -> str:
    """The CSV text of one value (see the module docstring)."""
    if value is None:
        return ""
    if isinstance(value, bool | np.bool_):
        return "true" if value else "false"
    if isinstance(value, float | np.floating):
        value = float(value)
        if math.isnan(value):
            return "nan"
        return repr(value) if math.isfinite(value) else ("inf" if value > 0 else "-inf")
    return str(value)


def to_csv(columns, rows) -> str:
    """CSV text of ``rows`` (dicts) under ``columns`` (missing keys: empty cells)."""
    return csv_text(columns, ([cell(row.get(c)) for c in columns] for row in rows))


def flags(estimate) -> str:
    if not estimate.vary:
        return "fixed"
    names = (
        ("undetermined", estimate.flagged),
        ("at bound", estimate.at_bound),
        ("other optima", estimate.ambiguous),
    )
    return ";".join(name for name, on in names if on)


def ranks(results: dict) -> dict:
    """``{model: (rank, delta_aicc)}`` by AICc among ``{model: FitResult}``."""
    aicc = {m: r.criteria.aicc for m, r in results.items()}
    finite = [v for v in aicc.values() if math.isfinite(v)]
    best = min(finite) if finite else math.nan
    order = sorted(aicc, key=lambda m: (not math.isfinite(aicc[m]), aicc[m]))
    return {m: (order.index(m) + 1, aicc[m] - best) for m in aicc}


def cohort_columns(models, responses) -> tuple[str, ...]:
    """Columns of ``cohort.csv`` for ``models`` (loaded) and ``responses`` (keys)."""
    head = ["dataset", "model", "dof", "success", "free_parameters", "points"]
    for key in responses:
        head += [f"{key}_fit_percent", f"{key}_r_squared"]
    head += ["rmse", "chi_square", "aic", "aicc", "bic", "delta_aicc", "rank", "identifiability"]
    names = dict.fromkeys(n for m in models for n in m.parameter_names)
    for name in names:
        head += [name, f"{name}_lower95", f"{name}_upper95", f"{name}_flags"]
    return tuple(head)


def cohort_rows(results: dict) -> list[dict]:
    """Rows of ``cohort.csv`` from ``{label: {model: FitResult}}`` (orders kept)."""
    rows = []
    for label, fits in results.items():
        ranked = ranks(fits)
        for model, r in fits.items():
            c = r.criteria
            row = {
                "dataset": label,
                "model": model,
                "dof": r.dof,
                "success": bool(r.success),
                "free_parameters": c.free_parameters,
                "points": c.points,
                "rmse": r.goodness[0].rmse,
                "chi_square": c.chi_square,
                "aic": c.aic,
                "aicc": c.aicc,
                "bic": c.bic,
                "rank": ranked[model][0],
                "delta_aicc": ranked[model][1],
                "identifiability": f"{r.identifiability.rank}/{r.identifiability.free_parameters}",
            }
            for g in r.goodness:
                row[f"{g.response}_fit_percent"] = g.fit_percent
                row[f"{g.response}_r_squared"] = g.r_squared
            for e in r.estimates:
                row[e.name] = e.value
                row[f"{e.name}_lower95"] = e.lower95
                row[f"{e.name}_upper95"] = e.upper95
                row[f"{e.name}_flags"] = flags(e)
            rows.append(row)
    return rows


def population_rows(results: dict, models) -> list[dict]:
    """Rows of ``population.csv`` (see the module docstring)."""
    rows = []
    for model in models:
        fits = [f[model.name] for f in results.values() if model.name in f]
        for name in model.parameter_names:
            values, counts = [], {"undetermined": 0, "fixed": 0, "unconverged": 0}
            unit = model.parameter_units[name]
            for r in fits:
                e = r.parameters[name]
                if not r.success:
                    counts["unconverged"] += 1
                elif not e.vary:
                    counts["fixed"] += 1
                elif e.flagged:
                    counts["undetermined"] += 1
                else:
                    values.append(e.value)
            rows.append({"model": model.name, "parameter": name, "unit": unit, **counts})
            rows[-1].update(describe(np.asarray(values, float)))
    return rows


def describe(values: np.ndarray) -> dict:
    """n, mean, sd, cv, median, quartiles, range and the t interval of the mean."""
    n = int(values.size)
    if n == 0:
        return {"n": 0}
    mean = float(np.mean(values))
    q1, median, q3 = (float(q) for q in np.percentile(values, [25, 50, 75]))
    out = {
        "n": n,
        "mean": mean,
        "median": median,
        "q1": q1,
        "q3": q3,
        "iqr": q3 - q1,
        "min": float(values.min()),
        "max": float(values.max()),
    }
    if n >= 2:
        import scipy.stats  # a second of import, spent only where the tables are made

        sd = float(np.std(values, ddof=1))
        half = float(scipy.stats.t.ppf(0.975, n - 1)) * sd / math.sqrt(n)
        out.update(sd=sd, cv=sd / mean, mean_lower95=mean - half, mean_upper95=mean + half)
    return out


def wins_rows(results: dict, models) -> list[dict]:
    """Rows of ``wins.csv`` (see the module docstring)."""
    counts = {m.name: {"model": m.name, "datasets": 0, "first": 0, "within_2": 0} for m in models}
    for fits in results.values():
        for model, (rank, delta) in ranks(fits).items():
            counts[model]["datasets"] += 1
            counts[model]["first"] += rank == 1
            counts[model]["within_2"] += bool(delta <= DELTA_AICC_CLOSE)
    return list(counts.values())
