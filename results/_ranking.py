"""A saved model ranking: the fits of several models to one dataset and their table.

``ranking.json`` (``"schema": "seatfit.ranking"``, ``"schema_version": 1``) holds the
dataset record, the criterion, the responses, the hold-out bands, the seed, the starts
per search round, one row per model (the :data:`COLUMNS`, full precision, and
``fit_json``: the model's ``fit.json`` relative to the folder) and the package
versions. Non-finite floats follow ``fit.json`` (``_result_json.py``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from seatfit._errors import FitError
from seatfit._io import write_text
from seatfit.results._result import FitResult
from seatfit.results._result_json import decode_float, json_ready, read_schema_json

#: Models whose AICc differ by less than this are not separated by the data
#: (Burnham and Anderson: ΔAICc < 2 means substantial support for both).
SEPARATION_DELTA_AICC = 2.0
SCHEMA = "seatfit.ranking"
SCHEMA_VERSION = 1

#: Columns of the ranking table, in order.
COLUMNS = (
    "rank",
    "model",
    "dof",
    "free_parameters",
    "fit_percent",
    "r_squared",
    "rmse",
    "max_error",
    "aic",
    "aicc",
    "bic",
    "holdout_error",
    "peak_frequency_data_hz",
    "peak_frequency_model_hz",
    "peak_value_data",
    "peak_value_model",
    "identifiability",
    "confirmed",
    "delta_aicc",
    "akaike_weight",
)


@dataclass(frozen=True, eq=False)
class Ranking:
    """Fits of several models to one dataset, and the table that ranks them."""

    dataset: dict
    criterion: str
    responses: tuple[str, ...]
    holdout_bands: int
    seed: int
    starts: int
    rows: tuple[dict, ...]
    results: dict[str, FitResult]
    versions: dict[str, str]

    @property
    def best(self) -> str:
        """Name of the model ranked first."""
        return next(r["model"] for r in self.rows if r["rank"] == 1)

    @property
    def verdict(self) -> list[str]:
        """What the ranking can and cannot say, in sentences (for every rendering).

        Models within ΔAICc 2 of the best are not separated by the data; a model whose
        optimum is not confirmed (``Multistart.confirmed``) may rank too low.
        """
        close = [r["model"] for r in self.rows if r["delta_aicc"] < SEPARATION_DELTA_AICC]
        lines = []
        if len(close) > 1:
            lines.append(
                f"The data do not separate {', '.join(close)}: their AICc values lie within "
                f"{SEPARATION_DELTA_AICC:g} of each other."
            )
        open_ = [n for n, r in self.results.items() if not r.multistart.confirmed]
        if open_:
            lines.append(
                f"The optimum of {', '.join(open_)} is not confirmed by "
                f"{next(iter(self.results.values())).multistart.required} independent "
                "paths of the search: a lower cost may exist, so this ranking is provisional for "
                f"{'it' if len(open_) == 1 else 'them'}; rank again with other seeds and a "
                "larger budget, and compare, before relying on this ranking."
            )
        return lines

    def table(self):
        """The ranking table as a pandas DataFrame, ordered by rank."""
        import pandas as pd

        return pd.DataFrame(list(self.rows), columns=list(COLUMNS)).sort_values("rank")

    def save(self, folder) -> Path:
        """``ranking.json`` and ``<model>/fit.json`` in ``folder`` (atomic writes)."""
        folder = Path(folder)
        for name, result in self.results.items():
            result.save(folder / name / "fit.json")
        body = {
            "schema": SCHEMA,
            "schema_version": SCHEMA_VERSION,
            "dataset": self.dataset,
            "criterion": self.criterion,
            "responses": list(self.responses),
            "holdout_bands": self.holdout_bands,
            "seed": self.seed,
            "starts": self.starts,
            "rows": [dict(r, fit_json=f"{r['model']}/fit.json") for r in self.rows],
            "versions": self.versions,
        }
        return write_text(folder / "ranking.json", json.dumps(json_ready(body), indent=1) + "\n")

    @classmethod
    def load(cls, folder) -> Ranking:
        """Read a saved ranking folder back (no refitting)."""
        folder = Path(folder)
        path = folder / "ranking.json"
        if not path.is_file():
            raise FitError(
                "no ranking.json here",
                where=str(folder),
                fix="give a folder that `seatfit rank` or reports.write_ranking wrote",
            )
        data = read_schema_json(
            path, SCHEMA, SCHEMA_VERSION, "ranking.json of a rank", "rerun `seatfit rank`"
        )
        try:
            rows = tuple(
                {k: decode_float(v) for k, v in r.items() if k != "fit_json"} for r in data["rows"]
            )
            results = {r["model"]: FitResult.load(folder / r["model"] / "fit.json") for r in rows}
            return cls(
                dataset=data["dataset"],
                criterion=data["criterion"],
                responses=tuple(data["responses"]),
                holdout_bands=data["holdout_bands"],
                seed=data["seed"],
                starts=data["starts"],
                rows=rows,
                results=results,
                versions=data["versions"],
            )
        except (KeyError, TypeError, AttributeError) as exc:
            raise FitError(
                f"ranking.json is incomplete or damaged ({exc!r})", where=str(path)
            ) from None
