"""The protocol's global search: multistart, then basin hopping, in rounds, polished.

On curves that no model fits exactly the larger models have many local optima whose
costs differ by a few per cent, and Levenberg-Marquardt ends short of most of them
(it cannot see the negative curvature along their valleys). The lowest optima have
small basins: few independent starts reach them, but they lie near other good optima
in parameter space, so perturbing good end points finds them far more often than new
starts do. The best cost found is evidence of the global optimum only when several
*independent* search paths reach it. So:

1. **Design** (first round): the starting set, then
   ``_starts.mixed_starts`` (link dynamics and box, alternating), seeded,
   ``starts`` runs; a new epoch (3.) draws a new design. Extra starts (``extra``,
   e.g. a lower model's optima embedded through the body regions, ``_nesting.py``)
   run in the first round too.
2. **Hops** (later rounds): the best end point of each of the :data:`HOP_LINEAGES`
   lowest-cost *lineages* is perturbed, ``starts`` runs in all shared among them in
   the proportions :data:`HOP_SHARES` (the best lineages get the most). A
   hop moves every internal coordinate by a Gaussian step of SD :data:`HOP_SCALE`
   times its box width (seeded), clipped to the box. Every :data:`CROSSOVER_EVERY`-th
   hop is a crossover instead (``_crossovers.py``): its parent's end point with some
   links taken from another of the best lineages' end points, so that regions two
   lineages got right can meet. A run's lineage is the run it descends from
   (``root``): a design run, or a crossover; a hop belongs to its parent's
   lineage.
3. **Epochs**: a hop round that lowers the best cost of its epoch by less than
   ``rtol`` (relative) ends the epoch; the next round is a new design of ``starts``
   points (scrambled with a seed drawn from the seed and the round), and the hops and
   crossovers after it descend from the new epoch's runs only. A search whose hops
   circle one optimum would spend the rest of its budget there; a new epoch is an
   independent search, which may find a lower optimum, and whose lineages confirm the
   best only by reaching it on their own (6.).
4. **Engine**: every run of a round through the fitting method (the protocol's
   ``lm`` by default, ``_fit.PROTOCOL_METHOD``), in chunks shared with helper
   processes where the fit has them (``_helpers.py``; no result changes).
5. **Polish**: after each round the ``polish`` lowest-cost end points not yet
   polished (and within :data:`POLISH_WITHIN` of the best cost) are polished by
   trust-region steps on a second-order model of the cost (``_trust_region.py``), so
   that runs in one basin end at one point and their costs agree to rounding rather
   than to where LM stopped: first on the structured secant model (``J^T J + S``, one
   residual and Jacobian per step), then Newton steps on the full Hessian (central
   differences, 2 n + 1 evaluations per step) from where it stopped, which certify
   the stationary point in a step or two where the secant converged and finish the
   job where it did not. They run side by side in ``min(polish, starts)`` lanes: a
   round adds at most ``starts`` end points, and a lane beyond them would only repeat
   one. A lane whose point stops takes the next one (``_lm_lanes.py``), so a call of
   many points (a swap round's, 7.) costs about their summed steps over the lanes,
   not its slowest lane's steps for every few points.
6. **Confirmation**: the independent paths with a run whose final cost is within
   ``rtol`` (relative) of the best confirm it. A path is an independent lineage (one
   of the starting set or of the design; a lineage of an extra start or of a
   crossover is not): hops only ever perturb their own lineage's end points, so
   lineages that meet at one optimum reached it by separate paths. An epoch whose
   crossovers or extra starts reach the best but none of its independent lineages is
   one path too: its runs descend from its own design only, never from another
   epoch's (``results._result.independent_paths``). The search stops when
   ``required`` paths confirm the best and its swap round (7.) finds nothing lower
   (where it does, the paths had met at a higher copy of an optimum, and the search
   goes on; the epoch's hops go on from the lower point where the best was one of
   the epoch's own lineages', since an epoch's runs descend from its own design only),
   or when the budget (runs in all: design, hops and
   crossovers) is spent; then the result says the optimum is not confirmed.
7. **Swaps** (at a confirmation and after the budget, outside the budget, unless the
   budget is a single run, a local fit from the starting set): the best end
   point's series swaps (``_swaps.py``: the two links around a segment in series
   exchange their damping, stiffness or both) and bound flips (``_flips.py``: a
   coordinate it holds at one bound of the box moved to the other) run as one more
   round, and again from a new best they find, :data:`SWAP_ROUNDS` such rounds at most.
   An optimum's near-copy one exchange away can be lower, and no local move crosses
   to it: without this round a search can confirm the higher copy. Its points run
   both ways, each way a round of its own: polished straight from the exchanged
   points (5., in one call; ``polish_swaps``), then run by the method with the
   lowest few end points polished, as in the other rounds. The polish's trust region
   stays inside the lower copy's basin where the capped LM wanders off it from most
   exchanged points, so which exchange reached it, if any, turned on the last digits
   of the parent's end point; but LM's wandering runs reach lower optima farther off
   that the polish, staying put, never sees (``docs/search-history.md``). A swap or flip
   run belongs to its parent's lineage, so a best that only an exchange reached is
   not confirmed by it.

Everything is a function of the seed: the same call gives the same runs.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from seatfit._errors import FitError
from seatfit.fitting._crossovers import crossed, link_groups
from seatfit.fitting._flips import bound_flips
from seatfit.fitting._levenberg_marquardt import LMOptions
from seatfit.fitting._minimize import ENGINE_LOCK, Ends, Minimization, assemble, run_method
from seatfit.fitting._starts import mixed_starts
from seatfit.fitting._swaps import series_swaps, swapped
from seatfit.fitting._trust_region import compiled_trust_region
from seatfit.results import _status
from seatfit.results._result import independent_paths

#: Runs whose final cost is within this relative tolerance of the best reach it.
BEST_RTOL = 1e-6
#: Independent runs that must reach the best cost before the search stops.
REQUIRED_CONFIRMATIONS = 3
#: End points polished after each round (module, 5.).
POLISH = 4
#: Lanes of the polish (``_lm_lanes.py``): its steps are compute-bound, a step of L
#: lanes costing about L steps of one, so fewer lanes waste less where the points
#: polished together need very different numbers of steps (the lanes idle while the
#: longest finishes). Widths of 2 or more run the same batched code and gave the same
#: bits where compared (2, 3, 4 and 8; ``test_search.py`` holds 2 against 4); one lane
#: runs unbatched code, whose rounding differs.
POLISH_LANES = 2
#: End points above this factor of the best cost so far are not polished: polishing
#: lowers a cost by a few tens of per cent at most on the bundled curves, so they
#: cannot end at the best.
POLISH_WITHIN = 1.5
#: Stopping rules of the polish. The cost's own rounding noise is about 1e-13 relative
#: (the complex solves of the larger models), so a Newton step cannot show a smaller
#: reduction: ``ftol`` 1e-12 stops once the step predicts and makes less than that
#: (the cost is then settled to 12 digits, far inside :data:`BEST_RTOL`). Gradient
#: cosines of 1e-10 are far below the data's noise; at that rounding level they end
#: near 1e-8, so most polishes stop by ``ftol``.
POLISH_OPTIONS = LMOptions(
    max_iterations=600, ftol=1e-12, xtol=1e-12, gtol=1e-10, lanes=POLISH_LANES
)
#: Most steps of the polish's first stage, on the secant model. Its steps cost about a
#: twentieth of a Newton step on the full Hessian (one residual and Jacobian against
#: 2 n + 1) and it needs a few times as many to the same point, so it takes over the
#: long part of the way; the cap only bounds a run that crawls, which the Newton
#: stage then finishes.
POLISH_SECANT_ITERATIONS = 3000
#: Shares of a round's hops among the lowest-cost lineages, best first: the two best
#: get a quarter each, the next two an eighth, the next four a sixteenth. A lower
#: optimum near a parent has a small basin, so the best few parents get many hops
#: each; the other lineages keep some, because a best cost is confirmed only by
#: independent paths reaching it (``docs/search-history.md``: hit rates against even
#: shares, which differ little outside 7dof on the demo curve).
HOP_SHARES = (4, 4, 2, 2, 1, 1, 1, 1)
#: Lineages whose best end points the hops of a round perturb.
HOP_LINEAGES = len(HOP_SHARES)
#: SD of a hop's step per internal coordinate, as a fraction of the coordinate's box
#: width: 0.15 of a three-decade log box is one e-fold. Steps a third as large stay in
#: the parent's basin; the next optima down lie about an e-fold away.
HOP_SCALE = 0.15
#: Every this-many-th hop of a round is a crossover instead (``_crossovers.py``).
CROSSOVER_EVERY = 2
#: Most swap rounds of one swap stage (at a confirmation, or after the budget): the
#: best end point's swaps and flips, and again from a new best they found; each runs
#: both ways, as two rounds of the record (module, 7.).
SWAP_ROUNDS = 3


@dataclass(frozen=True)
class SearchRecord:
    """How the runs of a search came about, one entry per run (S,).

    ``origin``: ``"start"`` (the starting set), ``"design"``, ``"extra"``, ``"hop"``,
    ``"cross"``, ``"swap"`` or ``"flip"``;
    ``root``: the index of the run its lineage began at (itself for a design run
    or a crossover); ``round``: the round (from 0) it ran in; ``polished``: whether
    its end point was polished by Newton steps. ``confirmations``: independent
    paths (module, 6.) with a run within ``rtol`` of the best cost; ``required``: how many the
    search asked for; ``budget``: most runs allowed; ``rounds``: rounds run.
    """

    origin: tuple[str, ...]
    root: np.ndarray
    round: np.ndarray
    polished: np.ndarray
    confirmations: int
    required: int
    rtol: float
    budget: int | None
    rounds: int
    seconds: float | None = None
    timed_out: bool = False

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


def _epoch_design(problem, count: int, seed: int, round_index: int) -> np.ndarray:
    """(count, n_free) physical starts of an epoch beginning at ``round_index``: the
    first epoch's :func:`start_design`, a later one's :func:`mixed_starts` scrambled
    with a seed drawn from ``(seed, round_index)``. Not the same sequence continued:
    its blocks of 2^m points are digital shifts of one another, which cover the box
    alike, so every epoch would start from the same regions."""
    if round_index == 0:
        return start_design(problem, count, seed)
    drawn = int(np.random.SeedSequence([seed, round_index]).generate_state(1)[0])
    return mixed_starts(problem.parameters, problem.model.links, count, drawn)


def check_budget(starts: int, budget: int | None) -> int:
    """The budget in runs (``starts`` when None: one round); a user mistake is a FitError."""
    if isinstance(starts, bool) or int(starts) < 1:
        raise FitError(f"starts must be at least 1, got {starts}")
    budget = int(starts) if budget is None else budget
    if isinstance(budget, bool) or int(budget) < int(starts):
        raise FitError(
            f"the budget ({budget} starts) is smaller than one round ({starts} starts)",
            fix="give a budget of at least the number of starts per round",
        )
    return int(budget)


def check_seconds(seconds: float | None) -> float | None:
    """A time budget in seconds (None: none); a user mistake is a FitError."""
    if seconds is None:
        return None
    number = isinstance(seconds, int | float | np.number) and not isinstance(seconds, bool)
    try:
        value = float(seconds) if number else math.nan
    except OverflowError:  # an int beyond float64
        value = math.inf
    if not (math.isfinite(value) and value > 0):
        raise FitError(
            f"budget_s must be a positive number of seconds, got {seconds!r}",
            fix="give a time budget above 0 s, e.g. 90 s, or none",
        )
    return value


def search(
    problem,
    *,
    starts: int,
    budget: int | None,
    seed: int,
    method: str,
    options: LMOptions,
    seconds: float | None = None,
    extra=None,
    polish: int = POLISH,
    required: int = REQUIRED_CONFIRMATIONS,
    rtol: float = BEST_RTOL,
    swaps: bool = True,
    polish_swaps: bool = True,
    helpers=None,
    progress=None,
) -> tuple[Minimization, SearchRecord]:
    """Run the search on ``problem`` (a built :class:`~seatfit.fitting.Problem`).

    ``starts`` runs per round, ``budget`` runs at most (design, hops and crossovers; the last
    round is cut to fit; None: no limit), ``seconds`` a time budget (wall-clock s from
    the call, checked after each round; None: none), ``extra`` (E, n_free) physical
    values of extra starts (run in the first round, outside the budget). ``swaps``: the
    swap rounds (module, 7.); ``polish_swaps``: their points are polished straight from
    where they start, as well as run by the method with the ``polish`` lowest polished
    as in the other rounds; False: by the method only. ``helpers``:
    :class:`~seatfit.fitting._helpers.Helpers` that share each round's runs (the
    results are the same with them), or None. ``progress(stage, done, total)`` gets the
    round and best cost in ``stage`` and the runs done out of the budget (with a time
    budget: the runs in ``stage``, and the seconds spent out of it).
    """
    params = problem.parameters
    residual, args = problem.residual_function, problem.residual_args
    lo, hi = params.internal_bounds()
    extra = np.empty((0, params.n_free)) if extra is None else np.atleast_2d(extra)
    groups = link_groups(problem.model.links, params.free_names)
    starts_u, origin, roots, rounds_of, polished = [], [], [], [], []
    #: Per round, where its runs ended (polished in place).
    ends: list[Ends] = []
    # The swaps and flips of the best end point (module, 7.): not for a budget of one
    # run (a local fit from the starting set), nor for a problem without links (a
    # joint fit's view, whose coordinates are no link's).
    exchanges = swaps and (budget is None or budget > 1) and bool(problem.model.links)
    moves = series_swaps(problem.model.links, params.free_names) if exchanges else ()
    # End points polished per round.
    most = min(int(polish), int(starts))
    polisher = search_polisher(problem, most)
    done, round_index, confirmations = 0, 0, 0
    began, timed_out = time.perf_counter(), False

    def within_budget() -> bool:
        return (budget is None or done < budget) and not timed_out

    # The epoch: its first run, its best cost so far, and whether the next round is a
    # new design (a new epoch).
    epoch_first, epoch_best, fresh = 0, math.inf, True

    def run_round(u0, labels, root, local=False):
        """Run, store and polish one round's starts; ``local``: they are near-copies of
        an optimum (a swap round's), polished straight from where they start instead
        of run by the method first (module, 7.)."""
        nonlocal round_index, confirmations
        u0 = np.clip(u0, lo, hi)
        local = local and polisher is not None
        if local:
            ends.append(_polished(polisher, params, u0, lo, hi, args))
        else:
            ends.append(
                _run_padded(
                    method, residual, params, u0, lo, hi, options, args, seed, starts, helpers
                )
            )
        starts_u.append(u0)
        origin.extend(labels)
        roots.append(root)
        rounds_of.append(np.full(len(labels), round_index))
        polished.append(np.full(len(labels), local))
        if polisher is not None:
            _polish(polisher, most, params, lo, hi, args, ends, polished)
        confirmations = count_confirmations(
            _all(ends, "cost"), origin, np.concatenate(roots), np.concatenate(rounds_of), rtol
        )
        round_index += 1
        if progress is not None:
            stage = f"round {round_index}, best {float(np.nanmin(_all(ends, 'cost'))):.6g}"
            if seconds is None:
                progress(stage, done, budget)
            else:  # the bar measures the time budget, full once it is spent
                total = max(math.ceil(seconds), 1)
                spent = time.perf_counter() - began
                progress(
                    f"{stage}, {done} runs, seconds",
                    total if spent >= seconds else int(spent),
                    total,
                )

    #: End points whose swap round has run (once each).
    checked: set[int] = set()

    def exchange() -> bool:
        """The swap rounds from the best end point (module, 7.), at most
        :data:`SWAP_ROUNDS`; True when they lowered the best cost."""
        lowered = False
        for _ in range(SWAP_ROUNDS if exchanges else 0):
            all_cost = _all(ends, "cost")
            if not np.any(np.isfinite(all_cost)):
                break
            best = int(np.nanargmin(all_cost))
            if best in checked:
                break
            checked.add(best)
            at = _all(ends, "u")[best]
            flips = bound_flips(at, lo, hi)
            if not len(moves) + len(flips):
                break
            points = np.vstack([swapped(at, moves), flips])
            labels = ["swap"] * len(moves) + ["flip"] * len(flips)
            lineage = np.full(len(labels), np.concatenate(roots)[best])
            if polish_swaps:
                run_round(points, labels, lineage, local=True)
            run_round(points, labels, lineage)
            if np.nanmin(_all(ends, "cost")) >= all_cost[best] * (1.0 - rtol):
                break  # nothing lower one exchange away: the best stands
            lowered = True
        return lowered

    while within_budget():
        size = starts if budget is None else min(starts, budget - done)
        first = len(origin)
        if fresh:
            design = _epoch_design(problem, size, seed, round_index)
            u0 = params.to_internal(np.asarray(design, np.float64))
            labels = ["start" if round_index == 0 else "design"] + ["design"] * (size - 1)
            if round_index == 0 and len(extra):
                u0 = np.vstack([u0, params.to_internal(np.asarray(extra, np.float64))])
                labels += ["extra"] * len(extra)
            root = first + np.arange(len(labels))
            epoch_first, epoch_best = first, math.inf
        else:
            final_u, lineage = _all(ends, "u"), np.concatenate(roots)
            cost = epoch_costs(_all(ends, "cost"), lineage, epoch_first)
            u0, root = _hops(final_u, cost, lineage, size, lo, hi, (seed, round_index))
            u0, root, labels = _crossovers(
                u0, root, final_u, cost, lineage, groups, first, (seed, round_index, 1)
            )
        done += size
        run_round(u0, labels, root)
        timed_out = seconds is not None and time.perf_counter() - began >= seconds
        # A confirmed best stops the search only if its swap round finds nothing lower:
        # paths that meet at an optimum with a lower copy one exchange away confirm
        # the higher copy. Where the round lowers it, the search goes on, and so does
        # the epoch from the lower point where the best was one of its own lineages'.
        # (With the budget spent, the swap round runs once, below.)
        if confirmations >= required and within_budget() and not exchange():
            break
        own = epoch_costs(_all(ends, "cost"), np.concatenate(roots), epoch_first)
        now = float(np.nanmin(np.append(own, np.inf)))
        fresh = not now < epoch_best * (1.0 - rtol)
        epoch_best = min(epoch_best, now)
    else:  # the budget is spent, confirmed or not: the best's swap round
        exchange()
    # The time ended the search where neither the runs nor a confirmation would have.
    timed_out = timed_out and (budget is None or done < budget) and confirmations < required
    solution = assemble(params, np.concatenate(starts_u), _joined(ends), method, None)
    record = SearchRecord(
        origin=tuple(origin),
        root=np.concatenate(roots),
        round=np.concatenate(rounds_of),
        polished=np.concatenate(polished),
        confirmations=int(confirmations),
        required=int(required),
        rtol=float(rtol),
        budget=None if budget is None else int(budget),
        rounds=round_index,
        seconds=None if seconds is None else float(seconds),
        timed_out=bool(timed_out),
    )
    return solution, record


def epoch_costs(cost, root, epoch_first: int) -> np.ndarray:
    """(S,) ``cost`` of the runs whose lineage the epoch beginning at run ``epoch_first``
    began (``root >= epoch_first``), inf for the others: an epoch's hops, crossovers and
    best come from its own lineages. The swap runs of an earlier epoch's best (step 6)
    run during a later epoch but keep that best's lineage, so they are not its own."""
    return np.where(np.asarray(root) >= epoch_first, cost, np.inf)


def _hops(final_u, cost, root, count, lo, hi, seed) -> tuple[np.ndarray, np.ndarray]:
    """(count, n_free) internal hop starts and (count,) their lineages (see module).

    Parents: the best end point of each of the :data:`HOP_LINEAGES` lowest-cost
    lineages, hops dealt out in the proportions :data:`HOP_SHARES` (of the parents
    there are) in passes from the best.
    """
    parents = _lineage_bests(cost, root)
    if not parents:  # nothing finite to hop from: every end point failed
        parents = [0]
    # One hop to each parent, then one more to each whose share is above 1, and so on:
    # a round of fewer hops than parents still spreads them over the best lineages.
    shares = HOP_SHARES[: len(parents)]
    deal = [p for k in range(max(shares)) for p, s in zip(parents, shares, strict=True) if s > k]
    chosen = np.array([deal[j % len(deal)] for j in range(count)])
    rng = np.random.default_rng(seed)
    step = HOP_SCALE * (hi - lo) * rng.standard_normal((count, lo.size))
    return final_u[chosen] + step, root[chosen]


def _crossovers(hop_u, hop_root, final_u, cost, root, groups, first_index, seed):
    """The hop round ``hop_u`` (H, n), ``hop_root`` (H,) with every
    :data:`CROSSOVER_EVERY`-th hop replaced by a crossover (``_crossovers.py``): its
    first parent is the best end point of the hop's lineage, its second that of
    another of the :data:`HOP_LINEAGES` best lineages, drawn at random. A crossover
    starts a lineage of its own: its root is its own run index (``first_index`` is the
    round's first). Returns starts, roots and origin labels."""
    u, lineage = np.array(hop_u), np.array(hop_root)
    labels = ["hop"] * len(u)
    parents = _lineage_bests(cost, root)
    if len(parents) < 2:
        return u, lineage, labels
    best_of = {int(root[p]): p for p in parents}
    rng = np.random.default_rng(seed)
    for j in range(CROSSOVER_EVERY - 1, len(u), CROSSOVER_EVERY):
        first = best_of[int(hop_root[j])]
        others = [p for p in parents if p != first]
        second = others[int(rng.integers(len(others)))]
        u[j] = crossed(final_u[first], final_u[second], groups, rng)
        lineage[j], labels[j] = first_index + j, "cross"
    return u, lineage, labels


def _lineage_bests(cost, root) -> list[int]:
    """The best run of each of the :data:`HOP_LINEAGES` lowest-cost lineages, best
    first (failed runs are no lineage's best)."""
    cost = np.where(np.isfinite(cost), cost, np.inf)
    best_of = {}
    for i in np.argsort(cost, kind="stable"):
        if np.isfinite(cost[i]):
            best_of.setdefault(int(root[i]), int(i))
    return list(best_of.values())[:HOP_LINEAGES]


def _joined(ends: list[Ends]) -> Ends:
    """The rounds' :class:`Ends` as one, in run order."""
    return Ends(*(_all(ends, field) for field in Ends._fields))


def _all(ends: list[Ends], field: str) -> np.ndarray:
    """One field of the rounds' :class:`Ends`, in run order: the search reads costs and
    end points after every round, and joining the Jacobians too (S x N x n) each time
    would copy them for nothing."""
    return np.concatenate([getattr(e, field) for e in ends])


#: The integer fields of :class:`Ends` (the others are float64).
_ENDS_DTYPE = {"iterations": np.int64, "status": np.int64}


def _run_padded(
    method, residual, params, u0, lo, hi, options, args, seed, rows, helpers=None
) -> Ends:
    """``run_method`` on ``u0`` (S, n) in calls of ``rows`` starts each (``helpers.rows``
    with ``helpers``, which share the calls), the last padded with NaN starts (which
    stop before their first step): one compiled shape for every round, whatever its
    size. Returns the :class:`Ends` of the S starts, as writable float64 and int64
    arrays (the polish updates them in place)."""
    rows = rows if helpers is None else helpers.rows
    padded = np.vstack([u0, np.full((-len(u0) % rows, u0.shape[1]), np.nan)])
    chunks = np.split(padded, len(padded) // rows)

    def local(chunk):
        return run_method(method, residual, params, chunk, lo, hi, options, args, seed)[0]

    parts = [local(c) for c in chunks] if helpers is None else helpers.run(local, chunks)
    n = len(u0)
    joined = _joined(parts)
    return Ends(
        *(
            np.array(a[:n], dtype=_ENDS_DTYPE.get(k, np.float64))
            for k, a in zip(Ends._fields, joined, strict=True)
        )
    )


class Polisher(NamedTuple):
    """``run(u (slots, n), count, base, lo, hi, args) -> LMResult``: the polish of the
    first ``count`` of ``slots`` points (one compiled shape for any number of them)."""

    run: Callable
    slots: int


def search_polisher(problem, most: int) -> Polisher | None:
    """The polisher of a search of ``problem`` that polishes ``most`` end points per
    round, or None where ``most`` is 0: in at most :data:`POLISH_LANES` lanes, with the
    slots of a swap round's runs (the problem's series swaps, and a flip per coordinate
    at most), all polished in one call. The slots are the same whether or not the
    search runs swap rounds or polishes their points straight (``polish_swaps``): they
    only pad the call, so every search of a problem in as many lanes shares one
    compiled polish (a ranking's refits reuse the full fit's)."""
    if not most:
        return None
    params = problem.parameters
    moves = series_swaps(problem.model.links, params.free_names)
    slots = max(most, len(moves) + params.n_free)
    width = min(POLISH_LANES, most)
    return _polisher(problem.residual_function, params.layout, width, slots)


def _polisher(residual, layout, width: int, slots: int) -> Polisher:
    """The two stages of the polish (module, 5.) in ``width`` lanes, refilled as points
    finish: the Newton stage from where the secant stage stopped (or from the start,
    where the secant failed), iterations summed, status the Newton stage's."""
    options = replace(POLISH_OPTIONS, lanes=width)
    first = compiled_trust_region(
        residual, layout, replace(options, max_iterations=POLISH_SECANT_ITERATIONS), "secant"
    )
    second = compiled_trust_region(residual, layout, options, "exact")

    # The choice of start and the sum of iterations are numpy: run eagerly in JAX,
    # each would compile an operation of its own for every shape.
    def polish(u, count, base, lo, hi, args):
        out = first(u, base, lo, hi, args, count)
        start = np.where(np.isfinite(np.asarray(out.cost))[:, None], np.asarray(out.u), u)
        last = second(start, base, lo, hi, args, count)
        return last._replace(iterations=np.asarray(last.iterations) + np.asarray(out.iterations))

    return Polisher(polish, slots)


def _polished(polisher: Polisher, params, u, lo, hi, args) -> Ends:
    """The polish of the internal points ``u`` (P <= ``polisher.slots``, n) in one call:
    their :class:`Ends`, as writable float64 and int64 arrays."""
    # One compiled shape: fill the slots with copies of the first point, which the
    # call does not run.
    padded = np.vstack([u, np.repeat(u[:1], polisher.slots - len(u), 0)])
    with ENGINE_LOCK:
        out = polisher.run(padded, len(u), params.base_values(), lo, hi, args)
        # Sliced in numpy: a slice of a JAX array compiles an operation per shape.
        return Ends(
            *(
                np.array(
                    np.asarray(getattr(out, k))[: len(u)], dtype=_ENDS_DTYPE.get(k, np.float64)
                )
                for k in Ends._fields
            )
        )


def _polish(polisher: Polisher, most, params, lo, hi, args, ends: list[Ends], polished):
    """Polish the ``most`` (at most ``polisher.slots``) lowest-cost unpolished end points
    (in place, per round), in one call of ``polisher``."""
    all_cost = _all(ends, "cost")
    done = np.concatenate(polished)
    # Only end points that could plausibly polish down to the best one.
    finite = np.isfinite(all_cost) & ~done & (all_cost <= POLISH_WITHIN * np.nanmin(all_cost))
    order = [int(i) for i in np.argsort(np.where(finite, all_cost, np.inf)) if finite[i]]
    chosen = order[:most]
    if not chosen:
        return
    sizes = np.cumsum([0] + [len(e.cost) for e in ends])
    where = [(int(np.searchsorted(sizes, i, side="right")) - 1, i) for i in chosen]
    out = _polished(
        polisher, params, np.stack([ends[b].u[i - sizes[b]] for b, i in where]), lo, hi, args
    )
    for k, (b, i) in enumerate(where):
        j, here = i - sizes[b], ends[b]
        polished[b][j] = True
        if np.isfinite(out.cost[k]) and out.cost[k] <= here.cost[j]:
            here.u[j], here.cost[j], here.r[j], here.jac[j] = (
                out.u[k],
                out.cost[k],
                out.r[k],
                out.jac[k],
            )
            # The polish's own verdict: a converged Newton stop, or the LM status.
            if int(out.status[k]) in _status.CONVERGED:
                here.status[j] = int(out.status[k])
        here.iterations[j] += int(out.iterations[k])


def count_confirmations(cost: np.ndarray, origin, root: np.ndarray, rounds, rtol: float) -> int:
    """Independent paths (:func:`~seatfit.results._result.independent_paths`: the
    independent lineages, and the epochs that reached it by other lineages only) with a
    run within ``rtol`` (relative) of the best cost."""
    finite = np.where(np.isfinite(cost), cost, np.inf)
    best = finite.min()
    if not math.isfinite(best):
        return 0
    return independent_paths(origin, root, rounds, finite <= best * (1.0 + rtol))
