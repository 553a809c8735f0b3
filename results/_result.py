"""The result of fitting one model to one dataset: values, uncertainty, diagnostics.

A :class:`FitResult` is plain, immutable data. It prints a readable report
(``str(result)`` / :meth:`FitResult.report`), renders as HTML in a notebook, converts
to a pandas DataFrame and to ``lmfit.Parameters``, and saves to / loads from JSON
(see ``_result_json.py`` for the schema).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from seatfit.results._identifiability import Identifiability
from seatfit.results._metrics import GoodnessOfFit, InformationCriteria


@dataclass(frozen=True)
class Estimate:
    """One parameter of a fit, physical units (``unit``).

    ``lower95``/``upper95`` is the 95 % confidence interval from the linearisation at
    the optimum (Student t, N - k degrees of freedom), computed in log space for
    log-transformed parameters so it stays positive; infinite where undetermined.
    The interval is widened to include other multistart optima that fit within the
    95 % profile-likelihood threshold (then ``ambiguous`` is true). ``flagged`` marks
    an interval spanning more than a factor of 10; ``at_bound`` an optimum on the
    search box.
    """

    name: str
    unit: str
    value: float
    vary: bool
    stderr: float
    lower95: float
    upper95: float
    bound_lower: float
    bound_upper: float
    flagged: bool
    at_bound: bool
    ambiguous: bool


#: Origins of design runs: each round of them begins an epoch of the search.
DESIGN = ("start", "design")
#: Origins of the runs a search's budget counts (``fitting/_search.py``).
BUDGETED = (*DESIGN, "hop", "cross")
#: What an independent path of the search is, for the sentences of the results.
PATHS = "a start and the hops from it, or an epoch's crossovers and extra starts where none did"


def lineages(origin, root, size: int) -> tuple[np.ndarray, np.ndarray]:
    """(S,) each run's lineage (the run it began at: a design run or a
    crossover) and (S,) whether that lineage is independent: it began at the starting
    set or the design, not at an extra start (a lower model's optimum, which other runs
    did not have to find) nor at a crossover (which has two lineages' end points for
    parents). ``origin`` (S,) labels, ``root`` (S,) run indices; empty or None (files
    without lineages): every run is its own, from the design."""
    origin = list(origin) or ["design"] * size
    root = np.arange(size) if root is None else np.asarray(root)
    independent = np.array([origin[int(r)] not in ("extra", "cross") for r in root], bool)
    return root, independent


def run_epochs(origin, root, rounds, size: int) -> np.ndarray:
    """(S,) the epoch of each run (from 0): that of the round its lineage began in, an
    epoch being the rounds from one round of design runs to the next (``_search.py``).
    ``rounds`` (S,) or None (files without rounds: one epoch)."""
    if rounds is None or not len(origin):
        return np.zeros(size, int)
    rounds = np.asarray(rounds)
    root = np.arange(size) if root is None else np.asarray(root)
    designed = np.unique([int(r) for o, r in zip(origin, rounds, strict=True) if o in DESIGN])
    return np.maximum(np.searchsorted(designed, rounds[root], side="right") - 1, 0)


def independent_paths(origin, root, rounds, reached) -> int:
    """Independent search paths among the runs ``reached`` (S,) bool marks.

    Each independent lineage (:func:`lineages`) is a path; so is each epoch
    (:func:`run_epochs`) whose crossovers, extra starts or their hops reach it but none of
    its independent lineages: its runs descend from its own design only (and, in the
    first epoch, from the extra starts), never from another epoch's, so two epochs
    that reach one optimum reached it by separate paths. Such an epoch counts once
    however many of its lineages reached it, and not at all where one of its
    independent lineages did, since its crossovers descend from those lineages.
    """
    reached = np.asarray(reached, bool)
    size = reached.size
    lineage, independent = lineages(origin, root, size)
    epoch = run_epochs(origin, root, rounds, size)
    by_lineage = reached & independent
    covered = set(epoch[by_lineage].tolist())
    shared = set(epoch[reached & ~independent].tolist()) - covered
    return len(set(lineage[by_lineage].tolist())) + len(shared)


@dataclass(frozen=True)
class Multistart:
    """Every start of a multistart fit: final cost (weighted RSS), status, iterations
    and end point (physical values of the free parameters, SI units)."""

    cost: np.ndarray  # (S,)
    status: np.ndarray  # (S,) engine status codes
    iterations: np.ndarray  # (S,)
    final: np.ndarray  # (S, n_free), in ``FitResult.free_names`` order
    messages: dict[int, str]  # status code -> message
    best_index: int
    fraction_at_best: float  # share of starts within ``rtol`` of the best cost
    rtol: float
    origin: tuple[str, ...] = ()  # (S,) "start", "design", "extra", "hop", "cross", "swap", "flip"
    root: np.ndarray | None = None  # (S,) run each run's lineage began at
    round: np.ndarray | None = None  # (S,) search round of each run
    polished: np.ndarray | None = None  # (S,) end point polished by Newton steps
    confirmations: int = 0  # independent paths within ``rtol`` of the best cost
    required: int = 1  # confirmations the search asked for
    budget: int | None = 0  # most runs (design, hops and crossovers); None: no limit
    rounds: int = 1
    budget_s: float | None = None  # the search's time budget (s), or None
    timed_out: bool = False  # whether the time budget ended the search

    @property
    def budgeted_runs(self) -> int:
        """Runs the budget counts (design, hops and crossovers): the budget that repeats
        a search its time budget ended, with the same seed."""
        return sum(o in BUDGETED for o in self.origin) if self.origin else int(self.cost.size)

    @property
    def confirmed(self) -> bool:
        """Whether enough independent paths reached the best cost (``_search.py``)."""
        return self.confirmations >= self.required

    @property
    def confirmation_text(self) -> str:
        """``"yes (k)"`` or ``"NO (k of r)"``: independent paths at the best cost."""
        if self.confirmed:
            return f"yes ({self.confirmations})"
        return f"NO ({self.confirmations} of {self.required})"

    def independent_paths(self, reached) -> int:
        """:func:`independent_paths` of this search's runs ``reached`` (S,) marks."""
        return independent_paths(self.origin, self.root, self.round, reached)

    @property
    def epochs(self) -> int:
        """Epochs of the search (``fitting/_search.py``): rounds of design runs (1 for
        files without rounds)."""
        if self.round is None or not self.origin:
            return 1
        designed = {int(r) for o, r in zip(self.origin, self.round, strict=True) if o in DESIGN}
        return max(len(designed), 1)

    @property
    def _budget_text(self) -> str:
        runs = None if self.budget is None else f"{self.budget} runs"
        seconds = None if self.budget_s is None else f"{self.budget_s:g} s"
        return " or ".join(t for t in (runs, seconds) if t) or "none"

    def summary(self, seed: int | None = None) -> list[str]:
        """Sentences on the search and its evidence, for every rendering of a result."""
        origin = list(self.origin) or ["design"] * self.cost.size
        extra, hops, swaps = origin.count("extra"), origin.count("hop"), origin.count("swap")
        crosses, flips = origin.count("cross"), origin.count("flip")
        polished = int(np.sum(self.polished)) if self.polished is not None else 0
        best = float(self.cost[self.best_index])
        seeded = "" if seed is None else f", seed {seed}"
        lines = [
            f"{self.cost.size - extra - hops - swaps - crosses - flips} independent starts"
            + (f" and {hops} hops from their end points" if hops else "")
            + (f", {crosses} crossovers of two lineages' end points" if crosses else "")
            + (f", {swaps} series swaps of the best end points" if swaps else "")
            + (f", {flips} bound flips of the best end points" if flips else "")
            + f" in {self.rounds} round(s) of the search"
            + (f" ({self.epochs} epochs, budget" if self.epochs > 1 else " (budget")
            + f" {self._budget_text}{seeded})"
            + (f", and {extra} starts from the optima of contained lower models" if extra else "")
            + f"; {polished} end points polished by Newton steps."
        ]
        if self.timed_out:
            lines.append(
                f"The time budget of {self.budget_s:g} s ended the search after "
                f"{self.budgeted_runs} runs; a budget of {self.budgeted_runs} runs"
                + ("" if seed is None else f" with seed {seed}")
                + (" and the same extra starts" if extra else "")
                + " repeats it exactly."
            )
        if self.confirmed:
            lines.append(
                f"The best cost {best:.6g} is confirmed: {self.confirmations} independent "
                f"paths ({PATHS}) reach it within a relative {self.rtol:g} "
                f"({self.required} required)."
            )
        else:
            lines.append(
                f"NOT CONFIRMED: {self.confirmations} independent path(s) ({PATHS}) "
                f"reach the best cost {best:.6g} within a relative "
                f"{self.rtol:g} ({self.required} required), so a lower optimum may exist "
                "and comparisons with this fit are provisional; search again with other "
                "seeds and a larger budget, and keep the lowest cost, before relying on it."
            )
        optima = self.optima(6)
        if len(optima) > 1:
            lines.append(
                "Distinct optima (cost: independent paths reaching it): "
                + ", ".join(f"{o['cost']:.8g}: {o['independent']}" for o in optima)
                + "."
            )
        return lines

    def optima(self, limit: int = 10) -> list[dict]:
        """Distinct end points, best first: cost, runs reaching it (all), independent
        paths reaching it (:func:`independent_paths`), and the index of its best run.

        Runs are grouped by final cost within ``rtol`` of a group's lowest cost.
        """
        cost = np.where(np.isfinite(self.cost), self.cost, np.inf)
        order = np.argsort(cost, kind="stable")
        groups: list[dict] = []
        for i in order:
            if not np.isfinite(cost[i]):
                break
            if not (groups and cost[i] <= groups[-1]["cost"] * (1 + self.rtol)):
                if len(groups) == limit:
                    break
                groups.append({"cost": float(cost[i]), "index": int(i), "members": []})
            groups[-1]["members"].append(int(i))
        return [
            {
                "cost": g["cost"],
                "runs": len(g["members"]),
                "independent": self.independent_paths(np.isin(np.arange(cost.size), g["members"])),
                "index": g["index"],
            }
            for g in groups
        ]


@dataclass(frozen=True)
class Curve:
    """Data and fitted model of one fitted response at the fit's frequencies."""

    key: str
    unit: str
    data: np.ndarray  # (F,)
    std: np.ndarray | None  # (F,)
    model: np.ndarray  # (F,)
    weight: np.ndarray  # (F,)


@dataclass(frozen=True)
class Bootstrap:
    """Residual-resampling bootstrap: percentile 95 % intervals of each free parameter."""

    replicates: int
    seed: int
    converged_fraction: float
    intervals: dict[str, tuple[float, float]]


@dataclass(frozen=True, eq=False)
class FitResult:
    """A fitted model: see the attributes; ``values`` has every parameter in SI units."""

    model: str
    model_path: str
    dof: int
    segments: tuple[str, ...]
    dataset: dict
    responses: tuple[str, ...]
    frequency_hz: np.ndarray
    method: str
    seed: int
    starts: int
    preset: str | None
    refine: float | None
    total_mass_kg: float | None
    estimates: tuple[Estimate, ...]
    free_names: tuple[str, ...]
    correlation: np.ndarray
    goodness: tuple[GoodnessOfFit, ...]
    criteria: InformationCriteria
    identifiability: Identifiability
    multistart: Multistart
    curves: tuple[Curve, ...]
    success: bool
    message: str
    versions: dict[str, str]
    bootstrap: Bootstrap | None = None
    extra: dict = field(default_factory=dict)

    @property
    def values(self) -> dict[str, float]:
        """Every parameter's fitted (or fixed) value in SI units, by name."""
        return {e.name: e.value for e in self.estimates}

    @property
    def parameters(self) -> dict[str, Estimate]:
        """Every parameter with its uncertainty, by name."""
        return {e.name: e for e in self.estimates}

    def goodness_of(self, key: str) -> GoodnessOfFit:
        """The goodness of fit of the curve ``key`` (KeyError if it was not fitted)."""
        for g in self.goodness:
            if g.response == key:
                return g
        raise KeyError(key)

    def to_dataframe(self):
        """Parameters as a pandas DataFrame indexed by name."""
        import pandas as pd

        rows = [e.__dict__ for e in self.estimates]
        return pd.DataFrame(rows).set_index("name")

    def goodness_dataframe(self):
        """Goodness of fit per fitted curve as a pandas DataFrame indexed by response."""
        import pandas as pd

        return pd.DataFrame([g.to_dict() for g in self.goodness]).set_index("response")

    def multistart_dataframe(self):
        import pandas as pd

        m = self.multistart
        return pd.DataFrame(
            {
                "cost": m.cost,
                "status": m.status,
                "message": [m.messages.get(int(s), str(s)) for s in m.status],
                "iterations": m.iterations,
                **{name: m.final[:, i] for i, name in enumerate(self.free_names)},
            }
        ).rename_axis("start")

    def to_lmfit(self):
        """The parameters as ``lmfit.Parameters`` (values, vary, bounds, stderr)."""
        import lmfit

        params = lmfit.Parameters()
        for e in self.estimates:
            params.add(e.name, value=e.value, vary=e.vary, min=e.bound_lower, max=e.bound_upper)
            params[e.name].stderr = e.stderr if math.isfinite(e.stderr) else None
        return params

    def to_dict(self) -> dict:
        from seatfit.results._result_json import to_dict

        return to_dict(self)

    def save(self, path) -> None:
        """Write ``fit.json`` atomically (schema in ``_result_json.py``)."""
        from seatfit.results._result_json import save

        save(self, path)

    @classmethod
    def load(cls, path) -> FitResult:
        from seatfit.results._result_json import load

        return load(path)

    def __eq__(self, other) -> bool:
        if not isinstance(other, FitResult):
            return NotImplemented
        from seatfit.results._result_json import canonical

        return canonical(self) == canonical(other)

    __hash__ = None

    def report(self) -> str:
        """The readable report (rendered by :func:`seatfit.reports.fit_text`)."""
        from seatfit.reports import fit_text

        return fit_text(self)

    def __str__(self) -> str:
        return self.report()

    def _repr_html_(self) -> str:
        from seatfit.reports import fit_html

        return fit_html(self)
