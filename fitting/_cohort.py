"""``cohort``: every dataset of a group fitted with every model, resumably, anywhere.

Each (dataset, model) pair is one task: :func:`seatfit.fitting.fit` with the same
options, so a cohort's fit is bit for bit the single fit ``seatfit fit`` makes. Tasks
run where ``_executors.py`` puts them (this process, local worker processes, a Dask
cluster); the largest models go first so that small ones fill in behind them.

Output folder (nothing is lost when a run dies):

- ``<dataset>/<model>/fit.json`` as ``seatfit fit`` writes it, then
  ``<dataset>/<model>/task.json`` (schema ``seatfit.cohort_task``): the dataset's
  SHA-256 and path, the model file's SHA-256, the fit options and the seatfit version.
  Both are written atomically by this process as each task's result arrives, the
  task file last: it marks the result complete.
- A rerun skips every task whose ``task.json`` equals the one it would write and whose
  ``fit.json`` reads back, and fits the rest; so a run killed at any point resumes
  where it stopped, and changed data or options are refitted.
- ``cohort.csv``, ``population.csv``, ``wins.csv`` and ``errors.csv``
  (``_cohort_tables.py``), written at the end from every result.

A dataset that fails to read or validate, or a model that cannot be set up on a
dataset (a response it lacks), is a row of ``errors.csv``; the others go on.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from seatfit import __version__, datasets
from seatfit import models as model_library
from seatfit._errors import DatasetError, FitError, SeatfitError
from seatfit._io import write_text
from seatfit.fitting import _cohort_tables as tables
from seatfit.fitting._executors import run_tasks
from seatfit.fitting._fit import PROTOCOL_METHOD, check_bootstrap, fit
from seatfit.fitting._minimize import METHODS
from seatfit.fitting._problem import build_problem
from seatfit.fitting._rank import DEFAULT_MODELS
from seatfit.fitting._search import check_budget
from seatfit.results import FitResult, json_ready

TASK_SCHEMA = "seatfit.cohort_task"
TASK_SCHEMA_VERSION = 1
#: Options of :func:`seatfit.fitting.fit` a cohort passes on (with their defaults).
FIT_OPTIONS = {
    "responses": ("stht",),
    "starts": 64,
    "budget": None,
    "seed": 0,
    "method": PROTOCOL_METHOD,
    "preset": None,
    "refine": None,
    "free": None,
    "fix": None,
    "total_mass_kg": None,
    "fmin_hz": None,
    "fmax_hz": None,
    "bootstrap": 0,
}
#: The output tables, in the order they are written.
TABLES = ("cohort.csv", "population.csv", "wins.csv", "errors.csv")


@dataclass(frozen=True, eq=False)
class Cohort:
    """Fits of several models to several datasets, and the tables that sum them up.

    ``results``: ``{dataset label: {model name: FitResult}}`` (input and model order);
    ``errors``: one dict per failure (``_cohort_tables.ERROR_COLUMNS``); ``fitted`` and
    ``reused``: how many results this run computed and how many it took from the folder.
    """

    labels: tuple[str, ...]
    models: tuple[model_library.Model, ...]
    options: dict
    results: dict[str, dict[str, FitResult]]
    errors: tuple[dict, ...]
    fitted: int = 0
    reused: int = 0
    sources: dict = field(default_factory=dict)

    def rows(self) -> list[dict]:
        """Rows of ``cohort.csv``."""
        return tables.cohort_rows(self.results)

    def population(self) -> list[dict]:
        """Rows of ``population.csv``."""
        return tables.population_rows(self.results, self.models)

    def wins(self) -> list[dict]:
        """Rows of ``wins.csv``."""
        return tables.wins_rows(self.results, self.models)

    def table(self):
        """``cohort.csv`` as a pandas DataFrame."""
        import pandas as pd

        return pd.DataFrame(self.rows(), columns=list(self.columns()))

    def columns(self) -> tuple[str, ...]:
        return tables.cohort_columns(self.models, self.options["responses"])

    def save_tables(self, folder) -> list[Path]:
        """Write the four CSV tables into ``folder`` (atomically)."""
        folder = Path(folder)
        texts = {
            "cohort.csv": tables.to_csv(self.columns(), self.rows()),
            "population.csv": tables.to_csv(tables.POPULATION_COLUMNS, self.population()),
            "wins.csv": tables.to_csv(tables.WINS_COLUMNS, self.wins()),
            "errors.csv": tables.to_csv(tables.ERROR_COLUMNS, self.errors),
        }
        return [write_text(folder / name, texts[name]) for name in TABLES]


def fit_task(model: str, dataset, options: dict) -> FitResult:
    """One cohort task (runs in a worker): the single fit of ``model`` to ``dataset``."""
    return fit(model, dataset, **options)


def _model_sha256(model: model_library.Model) -> str:
    path = Path(model.path) if model.path else None
    data = path.read_bytes() if path is not None and path.is_file() else model.name.encode()
    return hashlib.sha256(data).hexdigest()


def task_record(label: str, dataset, model: model_library.Model, options: dict) -> dict:
    """The ``task.json`` a result of these inputs and options carries (JSON values)."""
    body = {
        "schema": TASK_SCHEMA,
        "schema_version": TASK_SCHEMA_VERSION,
        "dataset": label,
        "data_sha256": dataset.sha256(),
        "data_path": dataset.path,
        "model": model.name,
        "model_sha256": _model_sha256(model),
        "options": {k: list(v) if isinstance(v, tuple) else v for k, v in options.items()},
        "seatfit": __version__,
    }
    return json.loads(json.dumps(json_ready(body)))


def _reusable(folder: Path, record: dict) -> FitResult | None:
    """The saved result in ``folder`` when its task record is ``record``, else None."""
    try:
        saved = json.loads((folder / "task.json").read_text(encoding="utf-8"))
        if saved != record:
            return None
        return FitResult.load(folder / "fit.json")
    except (OSError, ValueError, SeatfitError):
        return None


def _check_options(options: dict) -> dict:
    if options.get("budget_s") is not None:
        raise FitError(
            "budget_s (seconds) is not offered for a cohort: its saved fits are reused when "
            "their options match, and a time budget makes a fit's runs depend on the machine",
            fix="give `budget` in starts",
        )
    options = {k: v for k, v in options.items() if k != "budget_s"}
    unknown = sorted(set(options) - set(FIT_OPTIONS))
    if unknown:
        raise FitError(
            f"unknown option(s) {', '.join(unknown)} for a cohort",
            fix=f"use: {', '.join(FIT_OPTIONS)}",
        )
    merged = {**FIT_OPTIONS, **options}
    merged["responses"] = tuple(merged["responses"])
    for key in ("free", "fix"):
        merged[key] = list(merged[key]) if merged[key] else None
    check_budget(merged["starts"], None)
    check_bootstrap(merged["bootstrap"])
    if merged["method"] not in METHODS:
        raise FitError(f"unknown method '{merged['method']}'", fix=f"use one of: {METHODS}")
    return merged


def cohort(
    data,
    *,
    out,
    models=DEFAULT_MODELS,
    workers: int = 1,
    scheduler: str | None = None,
    progress: Callable | None = None,
    **options,
) -> Cohort:
    """Fit every model in ``models`` to every dataset in ``data``; write into ``out``.

    ``data``: Datasets, file or folder paths, glob patterns, bundled dataset names or
    bundled cohort names (``"demo_subjects"``); ``models``: names or ``.toml`` paths;
    ``options``: those of :func:`seatfit.fitting.fit` (``responses``, ``starts``,
    ``budget``, ``seed``, ``method``, ``preset``, ``refine``, ``free``, ``fix``, ``total_mass_kg``,
    ``fmin_hz``, ``fmax_hz``, ``bootstrap``). ``workers > 1`` fits in that many local
    processes; ``scheduler`` (a Dask scheduler address, e.g. ``tcp://10.0.0.1:8786``)
    fits on that cluster instead. ``progress(done, total)`` is called as tasks finish
    (reused ones count as done at the start). See the module docstring for the folder.
    """
    options = _check_options(options)
    out = Path(out)
    if isinstance(models, str):
        models = [models]
    named = [str(m) for m in models]
    loaded = [model_library.load(m) for m in named]
    if not loaded:
        raise FitError("no model given", fix=f"e.g. {', '.join(DEFAULT_MODELS)}")
    if len({m.name for m in loaded}) != len(loaded):
        raise FitError("a model is named twice", fix="list each model once")
    single = isinstance(data, str | Path | datasets.Dataset)
    inputs = datasets.resolve_many([data] if single else list(data))
    protocol = {
        k: v
        for k, v in options.items()
        if k not in ("starts", "budget", "seed", "method", "bootstrap")
    }
    if all(item.dataset is None for item in inputs):
        first = inputs[0]
        raise DatasetError(
            f"none of the {len(inputs)} datasets could be read; the first: {first.error.line()}",
            fix="correct the files or the paths",
        )
    errors, results, sources = [], {}, {}
    todo, keys = [], []
    reused = 0
    for item in inputs:
        sources[item.label] = item.source
        if item.dataset is None:
            errors.append(_error(item.label, "", "read", item.source, item.error))
            continue
        results[item.label] = {}
        for name, model in zip(named, loaded, strict=True):
            try:
                build_problem(model, item.dataset, **protocol)
            except SeatfitError as exc:
                errors.append(_error(item.label, model.name, "setup", item.source, exc))
                continue
            results[item.label][model.name] = None
            record = task_record(item.label, item.dataset, model, options)
            folder = out / item.label / model.name
            saved = _reusable(folder, record)
            if saved is not None:
                results[item.label][model.name] = saved
                reused += 1
                continue
            todo.append((item, name, model, record))
            # Named by everything the result depends on: equal keys, equal results.
            digest = hashlib.sha256(json.dumps(record, sort_keys=True).encode()).hexdigest()
            keys.append(f"seatfit-cohort-{item.label}-{model.name}-{digest[:16]}")
    # Largest model first (stable: datasets in input order within a model order).
    order = sorted(range(len(todo)), key=lambda i: -todo[i][2].dof)
    todo = [todo[i] for i in order]
    keys = [keys[i] for i in order]
    total = reused + len(todo)
    if progress is not None:
        progress(reused, total)
    tasks = [(name, item.dataset, dict(options)) for item, name, _, _ in todo]
    done = reused
    for index, outcome in run_tasks(
        fit_task, tasks, workers=workers, scheduler=scheduler, keys=keys
    ):
        item, _, model, record = todo[index]
        if outcome.error is not None:
            del results[item.label][model.name]
            errors.append(_error(item.label, model.name, "fit", item.source, outcome.error))
        else:
            folder = out / item.label / model.name
            remove_leftovers(folder, ("fit.json", "task.json"))
            outcome.value.save(folder / "fit.json")
            write_text(folder / "task.json", json.dumps(record, indent=1, sort_keys=True) + "\n")
            results[item.label][model.name] = outcome.value
        done += 1
        if progress is not None:
            progress(done, total)
    results = {
        label: {m: r for m, r in fits.items() if r is not None} for label, fits in results.items()
    }
    result = Cohort(
        labels=tuple(i.label for i in inputs),
        models=tuple(loaded),
        options=options,
        results=results,
        errors=tuple(errors),
        fitted=len(todo),
        reused=reused,
        sources=sources,
    )
    remove_leftovers(out, TABLES)
    result.save_tables(out)
    return result


def remove_leftovers(folder: Path, names) -> None:
    """Delete the temporary files that an atomic write of ``names`` killed midway left
    in ``folder`` (``.<name>.<random><suffix>``, see ``seatfit._io.atomic_path``)."""
    for name in names:
        for path in folder.glob(f".{name}.*"):
            path.unlink(missing_ok=True)


def _error(label: str, model: str, stage: str, source: str, exc: SeatfitError) -> dict:
    line = exc.line() if isinstance(exc, SeatfitError) else str(exc)
    return {"dataset": label, "model": model, "stage": stage, "source": source, "error": line}
