"""``fit.json``: the saved form of a :class:`~seatfit.results.FitResult`.

Schema (``"schema": "seatfit.fit"``, ``"schema_version": 7``), one JSON object:

- ``model``, ``model_path``, ``dof``, ``segments``: the fitted model;
- ``dataset``: ``name``, ``sha256`` (of the data used, see ``Dataset.sha256``),
  ``path``, ``synthetic``, ``source``;
- ``responses``, ``frequency_hz`` (Hz), ``method``, ``seed``, ``starts``, ``preset``,
  ``refine`` (log-units SD or null), ``total_mass_kg``;
- ``estimates``: one object per parameter (name, unit, value, vary, stderr, lower95,
  upper95, bound_lower, bound_upper, flagged, at_bound, ambiguous), SI units;
- ``free_names``, ``correlation`` (matrix over free parameters);
- ``goodness`` (per response), ``criteria``, ``identifiability``, ``multistart``
  (per start: ``cost``, ``status``, ``iterations``, ``final`` = end point over
  ``free_names``, SI units; version 2 added ``final``; version 3 the search:
  per run ``origin`` ("start", "design", "extra"), ``round``, ``polished``, and
  ``confirmations``, ``required``, ``budget``, ``rounds``; version 4 the hops:
  ``origin`` "hop" or "swap" and per run ``root``, its lineage; version 5 the
  crossovers: ``origin`` "cross", and ``root`` the run a lineage began at, a
  first-round run or a crossover; version 6 the bound flips, ``origin`` "flip";
  version 7 the time budget: ``budget_s`` (seconds, or null), ``timed_out``, and
  ``budget`` null for no limit on runs),
  ``curves`` (data, std,
  model, weight per response), ``bootstrap`` (or null);
- ``success``, ``message``, ``versions`` (package versions), ``extra``.

Non-finite floats are written as the strings ``"Infinity"``, ``"-Infinity"`` and
``"NaN"`` so that the file is standard JSON.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict
from pathlib import Path

import numpy as np

from seatfit._errors import FitError
from seatfit._io import write_text
from seatfit.results._identifiability import Identifiability
from seatfit.results._metrics import GoodnessOfFit, InformationCriteria

SCHEMA = "seatfit.fit"
SCHEMA_VERSION = 7
_NONFINITE = {"Infinity": math.inf, "-Infinity": -math.inf, "NaN": math.nan}


def json_ready(value):
    """``value`` with numpy arrays and scalars as lists and numbers, non-finite floats
    as the strings of the module docstring: ready for ``json.dumps``."""
    if isinstance(value, dict):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_ready(v) for v in value]
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, (np.floating, float)):
        value = float(value)
        if math.isfinite(value):
            return value
        return "NaN" if math.isnan(value) else ("Infinity" if value > 0 else "-Infinity")
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def decode_float(value):
    """A float of a saved file: the non-finite markers back to floats."""
    # Only the three non-finite markers are decoded; other strings (names, units) stay.
    return _NONFINITE.get(value, value) if isinstance(value, str) else value


def _floats(values) -> np.ndarray:
    return np.array([decode_float(v) for v in np.ravel(values)], dtype=float).reshape(
        np.shape(values)
    )


def to_dict(result) -> dict:
    body = {k: getattr(result, k) for k in result.__dataclass_fields__}
    body["estimates"] = [asdict(e) for e in result.estimates]
    body["goodness"] = [g.to_dict() for g in result.goodness]
    body["criteria"] = result.criteria.to_dict()
    body["identifiability"] = result.identifiability.to_dict()
    body["multistart"] = asdict(result.multistart)
    body["curves"] = [asdict(c) for c in result.curves]
    body["bootstrap"] = None if result.bootstrap is None else asdict(result.bootstrap)
    return json_ready({"schema": SCHEMA, "schema_version": SCHEMA_VERSION, **body})


def canonical(result) -> str:
    return json.dumps(to_dict(result), sort_keys=True)


def save(result, path) -> Path:
    return write_text(path, json.dumps(to_dict(result), indent=1, sort_keys=True) + "\n")


def read_schema_json(path: Path, schema: str, version: int, what: str, rerun: str) -> dict:
    """The JSON object in ``path`` if it is ``schema`` at ``version``, else a FitError."""
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FitError("no such file", where=str(path), fix=f"give the {what}") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise FitError(f"not a JSON file ({exc})", where=str(path)) from None
    if not isinstance(data, dict) or data.get("schema") != schema:
        raise FitError(f"not a {schema} file", where=str(path), fix=f"give the {what}")
    if data.get("schema_version") != version:
        raise FitError(
            f"{path.name} schema version {data.get('schema_version')} is not the supported "
            f"version {version}",
            where=str(path),
            fix=f"{rerun} with this seatfit version",
        )
    return data


def load(path):
    path = Path(path)
    data = read_schema_json(path, SCHEMA, SCHEMA_VERSION, "fit.json of a fit", "refit")
    try:
        return from_dict(data)
    except (KeyError, TypeError, ValueError) as exc:
        raise FitError(f"fit.json is incomplete or damaged ({exc!r})", where=str(path)) from None


def from_dict(data: dict):
    from seatfit.results._result import Bootstrap, Curve, Estimate, FitResult, Multistart

    def floats_in(d: dict) -> dict:
        return {k: decode_float(v) for k, v in d.items()}

    ident = dict(data["identifiability"])
    ident["condition_number"] = decode_float(ident["condition_number"])
    ident["undetermined"] = [
        {**d, "log_stderr": decode_float(d["log_stderr"])} for d in ident["undetermined"]
    ]
    ms = data["multistart"]
    boot = data["bootstrap"]
    return FitResult(
        model=data["model"],
        model_path=data["model_path"],
        dof=data["dof"],
        segments=tuple(data["segments"]),
        dataset=data["dataset"],
        responses=tuple(data["responses"]),
        frequency_hz=_floats(data["frequency_hz"]),
        method=data["method"],
        seed=data["seed"],
        starts=data["starts"],
        preset=data["preset"],
        refine=data["refine"],
        total_mass_kg=data["total_mass_kg"],
        estimates=tuple(Estimate(**floats_in(e)) for e in data["estimates"]),
        free_names=tuple(data["free_names"]),
        correlation=_floats(data["correlation"]),
        goodness=tuple(GoodnessOfFit(**floats_in(g)) for g in data["goodness"]),
        criteria=InformationCriteria(**floats_in(data["criteria"])),
        identifiability=Identifiability.from_dict(ident),
        multistart=Multistart(
            cost=_floats(ms["cost"]),
            status=np.asarray(ms["status"], dtype=int),
            iterations=np.asarray(ms["iterations"], dtype=int),
            final=_floats(ms["final"]),
            messages={int(k): v for k, v in ms["messages"].items()},
            best_index=ms["best_index"],
            fraction_at_best=ms["fraction_at_best"],
            rtol=ms["rtol"],
            origin=tuple(ms["origin"]),
            root=np.asarray(ms["root"], dtype=int),
            round=np.asarray(ms["round"], dtype=int),
            polished=np.asarray(ms["polished"], dtype=bool),
            confirmations=ms["confirmations"],
            required=ms["required"],
            budget=ms["budget"],
            rounds=ms["rounds"],
            budget_s=decode_float(ms["budget_s"]),
            timed_out=ms["timed_out"],
        ),
        curves=tuple(
            Curve(
                key=c["key"],
                unit=c["unit"],
                data=_floats(c["data"]),
                std=None if c["std"] is None else _floats(c["std"]),
                model=_floats(c["model"]),
                weight=_floats(c["weight"]),
            )
            for c in data["curves"]
        ),
        success=data["success"],
        message=data["message"],
        versions=data["versions"],
        bootstrap=None
        if boot is None
        else Bootstrap(
            replicates=boot["replicates"],
            seed=boot["seed"],
            converged_fraction=boot["converged_fraction"],
            intervals={k: tuple(_floats(v)) for k, v in boot["intervals"].items()},
        ),
        extra=data["extra"],
    )
