"""The protocol's global search: multistart in rounds, polished, until confirmed.

On curves that no model fits exactly the larger models have many local optima whose
costs differ by a few per cent, and Levenberg-Marquardt ends short of most of them
(it cannot see the negative curvature along their valleys). The best cost found is
evidence of the global optimum only when several *independent* starts reach it. So:

1. **Design**: the starting set, then :func:`~seatfit.fitting.mixed_starts` (link
   dynamics and box, alternating), seeded; ``budget`` points in all, run in rounds of
   ``starts``. Extra starts (``extra``, e.g. a lower model's optima embedded through
   the body regions, ``_nesting.py``) run in the first round; they are not
   independent of the runs they came from, so they never count as confirmation.
2. **Engine**: every start of a round through the fitting method (LM by default).
3. **Polish**: after each round the ``polish`` lowest-cost end points not yet
   polished (and within :data:`POLISH_WITHIN` of the best cost) are polished by
   trust-region Newton steps on the full Hessian (``_newton.py``), so that runs in
   one basin end at one point and their costs agree to rounding rather than to where
   LM stopped.
4. **Confirmation**: the independent runs (the starting set and the design) whose
   final cost is within ``rtol`` (relative) of the best confirm it. The search stops
   when ``required`` runs confirm the best, or when the budget is spent; then the
   result says the optimum is not confirmed.

Everything is a function of the seed: the same call gives the same runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from seatfit._errors import FitError
from seatfit.fitting._levenberg_marquardt import LMOptions
from seatfit.fitting._minimize import ENGINE_LOCK, Minimization, assemble, run_method
from seatfit.fitting._newton import compiled_newton
from seatfit.fitting._starts import mixed_starts
from seatfit.results import _status

#: Runs whose final cost is within this relative tolerance of the best reach it.
BEST_RTOL = 1e-6
#: Independent runs that must reach the best cost before the search stops.
REQUIRED_CONFIRMATIONS = 3
#: End points polished by Newton steps after each round.
POLISH = 4
#: End points above this factor of the best cost so far are not polished: polishing
#: lowers a cost by a few tens of per cent at most on the bundled curves, so they
#: cannot end at the best.
POLISH_WITHIN = 1.5
#: Stopping rules of the polish: gradient cosines of 1e-10 are far below the data's
#: noise and reached by Newton steps in a few iterations once near the optimum.
POLISH_OPTIONS = LMOptions(max_iterations=600, ftol=1e-15, xtol=1e-12, gtol=1e-10, lanes=POLISH)

ORIGINS = ("start", "design", "extra")


@dataclass(frozen=True)
class SearchRecord:
    """How the runs of a search came about, one entry per run (S,).

    ``origin``: ``"start"`` (the starting set), ``"design"`` or ``"extra"`` (not
    independent); ``round``: the round (from 0) it ran in; ``polished``: whether its end
    point was polished by Newton steps. ``confirmations``: independent runs within
    ``rtol`` of the best cost; ``required``: how many the search asked for;
    ``budget``: most design runs allowed; ``rounds``: rounds run.
    """

    origin: tuple[str, ...]
    round: np.ndarray
    polished: np.ndarray
    confirmations: int
    required: int
    rtol: float
    budget: int
    rounds: int

    @property
    def confirmed(self) -> bool:
        return self.confirmations >= self.required


def start_design(problem, count: int, seed: int) -> np.ndarray:
    """(count, n_free) physical start values: the starting set, then the mixed design."""
    params = problem.parameters
    first = np.array([[params[n].value for n in params.free_names]])
    if count == 1:
        return first
    return np.vstack([first, mixed_starts(params, problem.model.links, count - 1, seed)])


def check_budget(starts: int, budget: int | None) -> int:
    """The budget in design runs (``starts`` when None); a user mistake is a FitError."""
    if isinstance(starts, bool) or int(starts) < 1:
        raise FitError(f"starts must be at least 1, got {starts}")
    budget = int(starts) if budget is None else budget
    if isinstance(budget, bool) or int(budget) < int(starts):
        raise FitError(
            f"the budget ({budget} starts) is smaller than one round ({starts} starts)",
            fix="give a budget of at least the number of starts per round",
        )
    return int(budget)


def search(
    problem,
    *,
    starts: int,
    budget: int,
    seed: int,
    method: str = "lm",
    options: LMOptions,
    extra=None,
    polish: int = POLISH,
    required: int = REQUIRED_CONFIRMATIONS,
    rtol: float = BEST_RTOL,
    progress=None,
) -> tuple[Minimization, SearchRecord]:
    """Run the search on ``problem`` (a built :class:`~seatfit.fitting.Problem`).

    ``starts`` per round, ``budget`` design runs at most (a multiple of nothing: the
    last round is cut to fit), ``extra`` (E, n_free) physical values of extra starts.
    ``progress(stage, done, total)`` gets the round and best cost in ``stage`` and the
    design runs done out of the budget.
    """
    params = problem.parameters
    residual, args = problem.residual_function, problem.residual_args
    lo, hi = params.internal_bounds()
    design = start_design(problem, budget, seed)
    extra = np.empty((0, params.n_free)) if extra is None else np.atleast_2d(extra)
    starts_u, final_u = [], []
    cost, iterations, status, origin, rounds_of, polished = [], [], [], [], [], []
    polisher = compiled_newton(residual, params.layout, POLISH_OPTIONS) if polish else None
    done, round_index, confirmations = 0, 0, 0
    while done < budget:
        batch = design[done : min(done + starts, budget)]
        labels = ["start" if done + i == 0 else "design" for i in range(len(batch))]
        if round_index == 0 and len(extra):
            batch = np.vstack([batch, extra])
            labels += ["extra"] * len(extra)
        u0 = np.clip(params.to_internal(np.asarray(batch, np.float64)), lo, hi)
        u, c, it, st, _ = run_method(method, residual, params, u0, lo, hi, options, args, seed)
        starts_u.append(u0)
        final_u.append(np.asarray(u, np.float64))
        cost.append(np.asarray(c, np.float64))
        iterations.append(np.asarray(it, np.int64))
        status.append(np.asarray(st, np.int64))
        origin += labels
        rounds_of.append(np.full(len(batch), round_index))
        polished.append(np.zeros(len(batch), bool))
        done += len(labels) - (len(extra) if round_index == 0 else 0)
        if polisher is not None:
            _polish(polisher, params, lo, hi, args, final_u, cost, iterations, status, polished)
        confirmations = _confirmations(np.concatenate(cost), origin, rtol)
        round_index += 1
        if progress is not None:
            best = float(np.nanmin(np.concatenate(cost)))
            progress(f"round {round_index}, best {best:.6g}", done, budget)
        if confirmations >= required:
            break
    solution = assemble(
        residual,
        params,
        np.concatenate(starts_u),
        np.concatenate(final_u),
        np.concatenate(cost),
        np.concatenate(iterations),
        np.concatenate(status),
        args,
        options,
        method,
        None,
    )
    record = SearchRecord(
        origin=tuple(origin),
        round=np.concatenate(rounds_of),
        polished=np.concatenate(polished),
        confirmations=int(confirmations),
        required=int(required),
        rtol=float(rtol),
        budget=int(budget),
        rounds=round_index,
    )
    return solution, record


def _polish(polisher, params, lo, hi, args, final_u, cost, iterations, status, polished):
    """Newton-polish the lowest-cost unpolished end points (in place, per round)."""
    all_cost = np.concatenate(cost)
    done = np.concatenate(polished)
    # Only end points that could plausibly polish down to the best one.
    finite = np.isfinite(all_cost) & ~done & (all_cost <= POLISH_WITHIN * np.nanmin(all_cost))
    order = [int(i) for i in np.argsort(np.where(finite, all_cost, np.inf)) if finite[i]]
    chosen = order[: POLISH_OPTIONS.lanes]
    if not chosen:
        return
    sizes = np.cumsum([0] + [len(c) for c in cost])
    where = [(int(np.searchsorted(sizes, i, side="right")) - 1, i) for i in chosen]
    points = np.stack([final_u[b][i - sizes[b]] for b, i in where])
    # One compiled shape: pad to the polish width with copies of the first point.
    padded = np.vstack([points, np.repeat(points[:1], POLISH_OPTIONS.lanes - len(points), 0)])
    with ENGINE_LOCK:
        out = polisher(padded, params.base_values(), lo, hi, args)
        u, c, it, st = (np.asarray(a) for a in (out.u, out.cost, out.iterations, out.status))
    for k, (b, i) in enumerate(where):
        j = i - sizes[b]
        polished[b][j] = True
        if np.isfinite(c[k]) and c[k] <= cost[b][j]:
            final_u[b][j], cost[b][j] = u[k], c[k]
            # The polish's own verdict: a converged Newton stop, or the LM status.
            if int(st[k]) in _status.CONVERGED:
                status[b][j] = int(st[k])
        iterations[b][j] += int(it[k])


def _confirmations(cost: np.ndarray, origin, rtol: float) -> int:
    finite = np.where(np.isfinite(cost), cost, np.inf)
    best = finite.min()
    if not math.isfinite(best):
        return 0
    independent = np.array([o != "extra" for o in origin])
    return int(np.sum(independent & (finite <= best * (1.0 + rtol))))
