"""The global search: bounds in the LM step, Newton polish, confirmation, rounds,
determinism, the result's evidence and its JSON form."""

from __future__ import annotations

from dataclasses import replace

import jax.numpy as jnp
import numpy as np
import pytest

from seatfit import FitError, datasets
from seatfit.fitting import LMOptions, Parameter, Parameters, _search, build_problem, fit, minimize
from seatfit.fitting._crossovers import crossed, link_groups
from seatfit.fitting._fit import BUDGET_ROUNDS, PROTOCOL_OPTIONS, SEARCH_OPTIONS
from seatfit.fitting._flips import bound_flips
from seatfit.fitting._levenberg_marquardt import held_at_bound, residual_and_jacobian
from seatfit.fitting._minimize import Ends
from seatfit.fitting._search import (
    BEST_RTOL,
    HOP_LINEAGES,
    HOP_SCALE,
    HOP_SHARES,
    POLISH,
    POLISH_LANES,
    POLISH_OPTIONS,
    Polisher,
    _crossovers,
    _epoch_design,
    _hops,
    _polished,
    _polisher,
    count_confirmations,
    epoch_costs,
    search,
    search_polisher,
    start_design,
)
from seatfit.fitting._swaps import series_swaps
from seatfit.fitting._trust_region import compiled_trust_region
from seatfit.models import load
from seatfit.results import FitResult, Multistart, _status

TIME_S = np.linspace(0.0, 4.0, 40)
DATA = 2.0 * np.exp(-1.2 * TIME_S) + 0.5 + 0.01 * np.random.default_rng(7).standard_normal(40)
ARGS = (jnp.asarray(TIME_S), jnp.asarray(DATA))


def decay(values, t, y):
    return values[0] * jnp.exp(-values[1] * t) + values[2] - y


def projected_cosines(residual, parameters, u, args):
    """Largest cosine between the residual and a Jacobian column of the parameters
    that are not held at a bound by the gradient (0 at a bound-constrained optimum)."""
    lo, hi = parameters.internal_bounds()
    both = residual_and_jacobian(residual, parameters.layout)
    r, jac = both(jnp.asarray(u), parameters.base_values(), args)
    held = np.asarray(held_at_bound(jac, r, jnp.asarray(u), lo, hi))
    jac, r = np.asarray(jac), np.asarray(r)
    norms = np.linalg.norm(jac, axis=0)
    cosines = np.abs(jac.T @ r) / (norms * np.linalg.norm(r))
    return float(np.max(np.where(held, 0.0, cosines))), held


def test_lm_moves_the_free_parameters_to_their_optimum_on_the_face_of_the_box():
    # The free optimum has k = 1.2; with k <= 0.8 the optimum is on that face, where A
    # and c must still be optimal: their gradient vanishes there (the step used to be
    # clipped to nothing and the run stopped with |gradient| of order the cost).
    parameters = Parameters(
        (
            Parameter("A", 1.0),
            Parameter("k", 0.5, lower=0.1, upper=0.8),
            Parameter("c", 0.0),
        )
    )
    m = minimize(decay, parameters, starts=np.array([[1.0, 0.5, 0.0]]), args=ARGS)
    assert m.success and m.values["k"] == pytest.approx(0.8, abs=1e-12)
    cosine, held = projected_cosines(decay, parameters, m.internal, ARGS)
    assert held.tolist() == [False, True, False]
    # gtol of the engine's default options is 1e-15; a converged run is within it or
    # stopped by ftol/xtol with a gradient many orders below the start's (of order 1).
    assert cosine < 1e-8


@pytest.fixture(scope="module")
def problem_7dof():
    return build_problem(load("7dof"), datasets.load("demo"), responses=("stht",))


def searched_polisher(p) -> Polisher:
    """The polisher a search of ``p`` builds: the tests below polish with the search's
    own compiled code (and so share its compilation with the fits)."""
    return search_polisher(p, POLISH)


def newton_only(p) -> Polisher:
    """The polish's Newton stage alone, in the slots and lanes of the search's
    polisher (the same compiled code as that stage)."""
    run = compiled_trust_region(
        p.residual_function,
        p.parameters.layout,
        replace(POLISH_OPTIONS, lanes=POLISH_LANES),
        "exact",
    )
    slots = searched_polisher(p).slots
    return Polisher(lambda u, count, *rest: run(u, *rest, count), slots)


def _lm_ends(p):
    """Two LM end points of ``p`` (a model on the demo curve) after 60 steps, far from
    stationary."""
    lo, hi = p.parameters.internal_bounds()
    options = LMOptions(max_iterations=60, ftol=1e-10, xtol=1e-10, gtol=1e-10, lanes=2)
    starts = np.vstack([p.parameters.to_internal()] * 2)
    starts[1] += 0.3  # a second start, inside the box
    lm = minimize(
        p.residual_function,
        p.parameters,
        starts=p.parameters.free_physical(np.clip(starts, lo, hi)),
        options=options,
        args=p.residual_args,
    )
    return p.parameters.to_internal(lm.runs.final), lm.runs.cost


def test_newton_polish_ends_at_a_stationary_point_below_where_lm_stopped(problem_7dof):
    p = problem_7dof
    lo, hi = p.parameters.internal_bounds()
    ends, lm_cost = _lm_ends(p)
    out = _polished(newton_only(p), p.parameters, ends, lo, hi, p.residual_args)
    cosines = []
    for k in range(2):
        # Never above where LM stopped (steps are accepted only when they lower it).
        assert float(out.cost[k]) <= lm_cost[k]
        cosine, _ = projected_cosines(
            p.residual_function, p.parameters, np.asarray(out.u[k]), p.residual_args
        )
        cosines.append(cosine)
        if int(out.status[k]) == 3:  # GTOL: the stationarity test itself
            assert cosine <= 1e-10 * (1 + 1e-9)
    # LM's end points after 60 steps are far from stationary (cosines ~1e-3); at least
    # one polish reaches a stationary point to the precision the central-difference
    # Hessian allows: its error, ~1e-10 of its largest eigenvalue (~1e3 here), i.e.
    # ~1e-7 absolute, is where the steps stop gaining, so cosines of order 1e-7.
    start_cosine, _ = projected_cosines(p.residual_function, p.parameters, ends[0], p.residual_args)
    assert min(cosines) <= 1e-6 < start_cosine


def test_the_search_polish_ends_where_newton_steps_alone_do(problem_7dof):
    # The search's polish: secant steps, then Newton steps from where they stopped.
    # From the same LM end points it must end where Newton steps alone end (the same
    # minimum of the same basin): costs within 1e-9 relative, far above the polish's
    # ftol (1e-12) and the cost's rounding (~1e-13), far below the 1e-6 at which two
    # runs count as one optimum; never above where LM stopped; a converged status.
    p = problem_7dof
    lo, hi = p.parameters.internal_bounds()
    ends, lm_cost = _lm_ends(p)
    two_stage = _polished(searched_polisher(p), p.parameters, ends, lo, hi, p.residual_args)
    newton = _polished(newton_only(p), p.parameters, ends, lo, hi, p.residual_args)
    assert np.all(two_stage.cost <= lm_cost)
    np.testing.assert_allclose(two_stage.cost, newton.cost, rtol=1e-9)
    assert set(two_stage.status.tolist()) <= set(_status.CONVERGED)


def test_the_polish_gives_the_same_bits_in_any_number_of_lanes_from_2():
    # The search polishes in POLISH_LANES lanes, fewer than the 4 points of a round,
    # on the ground that any width of 2 or more runs the same batched code: a point's
    # result is its own, whatever the lanes and whichever points share them. Five
    # points of 4dof on the demo curve (LM's two end points and three moved copies;
    # a small model, quick to compile) through POLISH_LANES and twice as many lanes,
    # refilled in different orders, must end bit for bit alike.
    p = build_problem(load("4dof"), datasets.load("demo"), responses=("stht",))
    lo, hi = p.parameters.internal_bounds()
    ends, _ = _lm_ends(p)
    moved = np.clip(ends[[0, 1, 0]] + np.array([[0.05], [-0.05], [0.1]]), lo, hi)
    points = np.vstack([ends, moved])
    searched = searched_polisher(p)  # POLISH_LANES lanes
    wider = _polisher(p.residual_function, p.parameters.layout, 2 * POLISH_LANES, searched.slots)
    two, four = (
        _polished(x, p.parameters, points, lo, hi, p.residual_args) for x in (searched, wider)
    )
    for field in Ends._fields:
        np.testing.assert_array_equal(getattr(two, field), getattr(four, field))


def linear(values, a, b):
    return a @ values - b


def test_a_newton_step_out_of_the_box_goes_to_the_bound_and_minimises_the_rest():
    # A quadratic cost with correlated coordinates whose free minimum, (2, -1), lies
    # beyond the upper bound 1 of x: the constrained minimum has x = 1 and y at its
    # minimiser given x. A Newton step clipped to the box alone points uphill here
    # (y's part of the step was chosen for x = 2), is rejected, and each rejection
    # quarters the trust radius. The step that puts x on its bound and minimises over
    # y reaches the minimum in two steps (the model is exact, the radius 1 suffices).
    a = jnp.array([[1.0, 1.0], [1.0, 1.2], [0.0, 0.1]])
    b = a @ jnp.array([2.0, -1.0])
    parameters = Parameters((Parameter("x", 0.0, lower=-1.0, upper=1.0), Parameter("y", 0.0)))
    lo, hi = parameters.internal_bounds()
    polish = compiled_trust_region(
        linear, parameters.layout, LMOptions(max_iterations=50, ftol=1e-12, lanes=1), "exact"
    )
    out = polish(jnp.zeros((1, 2)), parameters.base_values(), lo, hi, (a, b))
    y = float(np.linalg.lstsq(np.asarray(a[:, 1:]), np.asarray(b - a[:, 0]), rcond=None)[0][0])
    np.testing.assert_allclose(np.asarray(out.u[0]), [1.0, y], atol=1e-9)
    assert int(out.status[0]) in (1, 2, 3) and int(out.iterations[0]) <= 3


def test_the_search_runs_stop_at_the_search_cap_and_only_the_polish_goes_on():
    """Unpolished runs stop at :data:`SEARCH_OPTIONS`' cap, below the protocol's, and
    some 4dof runs on the demo curve are cut by it (they would go on at 400)."""
    m = fit("4dof", "demo", starts=8, budget=8, seed=0).multistart
    cap = SEARCH_OPTIONS.max_iterations
    assert cap < PROTOCOL_OPTIONS.max_iterations
    assert int(m.iterations[~m.polished].max()) == cap


@pytest.fixture(scope="module")
def easy_fit():
    """2dof on its own synthetic curve: one basin, every start reaches it."""
    return fit("2dof", "synthetic_2dof", starts=8, seed=0)


def test_a_search_stops_after_the_round_that_confirms_the_best(easy_fit):
    m = easy_fit.multistart
    # The design round confirms the best; the swaps of its end point (2 DOF: the main
    # body between its two links, 3 moves, then a flip per parameter held at a bound),
    # polished straight in one round and run by LM in the next, find nothing lower,
    # and the search stops.
    assert m.rounds == 3 and m.confirmed and m.confirmations >= m.required == 3
    assert m.budget == BUDGET_ROUNDS * 8
    assert m.origin[0] == "start" and set(m.origin[1:8]) == {"design"}
    moves = (m.cost.size - 8) // 2
    flips = moves - 3
    assert m.origin[8:] == (("swap",) * 3 + ("flip",) * flips) * 2
    assert m.round[8:].tolist() == [1] * moves + [2] * moves
    first = int(np.argmin(m.cost[:8]))
    assert m.root[8:].tolist() == [m.root[first]] * (2 * moves)
    best = m.cost.min()
    assert best >= m.cost[first] * (1 - BEST_RTOL)
    assert m.confirmations == int(np.sum(m.cost[:8] <= best * (1 + BEST_RTOL)))
    assert m.optima(1)[0]["independent"] == m.confirmations
    assert "is confirmed" in " ".join(m.summary())
    assert m.confirmation_text.startswith("yes")


def test_a_confirmed_best_that_its_swap_round_lowers_does_not_stop_the_search(
    problem_7dof, monkeypatch
):
    # Every round "confirms" its best (3 paths, patched). The first round's best is
    # one exchange above a lower optimum (7 DOF on the demo curve from 4 starts, as in
    # ``swap_search``): its swap rounds run at once, lower it, and the search goes on
    # with hops from there instead of stopping on a confirmed higher copy.
    monkeypatch.setattr(_search, "count_confirmations", lambda *args: 3)
    solution, record = search(
        problem_7dof, starts=4, budget=12, seed=0, method="lm", options=SEARCH_OPTIONS
    )
    origin, cost = np.array(record.origin), solution.runs.cost
    exchanged = np.isin(origin, ("swap", "flip"))
    assert origin[0] == "start" and not np.any(exchanged[:4]) and np.all(exchanged[4:8])
    resumed = 4 + int(np.argmax(~exchanged[4:]))
    assert resumed > 4 and origin[resumed] in ("hop", "cross")
    assert cost[4:resumed].min() < cost[:4].min() * (1 - BEST_RTOL)
    assert record.budget == 12 and np.sum(~exchanged) > 4


@pytest.fixture(scope="module")
def hard_fit():
    """7dof on the demo curve with a budget of one small round: not confirmed."""
    return fit("7dof", "demo", starts=8, budget=8, seed=3)


def test_an_unconfirmed_best_is_said_plainly(hard_fit):
    m = hard_fit.multistart
    assert m.budget == 8 and not m.confirmed and np.sum(m.round == 0) == 8
    # After the budget only swap rounds (7 DOF: 4 segments in series, 12 moves each,
    # then the flips), in pairs (polished straight, then by LM), each pair from a new
    # best.
    assert set(m.origin[8:]) <= {"swap", "flip"}
    assert m.origin.count("swap") == 12 * (m.rounds - 1)
    assert m.confirmation_text == f"NO ({m.confirmations} of 3)"
    # The result counts the paths at its best as the search did.
    assert m.optima(1)[0]["independent"] == m.confirmations
    text = str(hard_fit)
    assert "NOT CONFIRMED" in text and "other seeds and a larger budget" in text
    # The summary counts the swap rounds' runs of either kind.
    swaps, flips = m.origin.count("swap"), m.origin.count("flip")
    assert flips > 0 and f"{swaps} series swaps of the best end points, {flips} bound flips" in text
    # At most 4 end points of the search's rounds are polished per round, the best
    # among them, none above 1.5 times the best; every run of a straight swap round
    # (the first of each pair) is polished, whatever its cost.
    swap = np.array([o in ("swap", "flip") for o in m.origin])
    assert 1 <= int(np.sum(m.polished[~swap])) <= 4 * m.rounds
    assert m.polished[m.best_index]
    assert np.all(m.cost[m.polished & ~swap] <= 1.5 * m.cost.min())
    straight = np.isin(m.round, np.unique(m.round[swap])[0::2])
    assert np.all(m.polished[straight])
    assert not np.all(m.polished[swap & ~straight])


@pytest.fixture(scope="module")
def swap_search(problem_7dof):
    """A search of one round of 4 runs and its swap rounds, and the sizes of the calls
    of the method (``_run_padded``) it made."""
    calls = []
    run_padded = _search._run_padded
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(_search, "_run_padded", lambda *a: calls.append(len(a[3])) or run_padded(*a))
        solution, record = search(
            problem_7dof, starts=4, budget=4, seed=0, method="lm", options=SEARCH_OPTIONS
        )
    return solution, record, calls


def test_a_swap_round_is_polished_straight_and_run_by_the_method(problem_7dof, swap_search):
    # Each swap round's points run twice, in two rounds: first straight to the polish,
    # without the method (LM), each run ending where the search's polisher takes it
    # from its start; then the same points by the method, one call of them all.
    # The start comes back from physical values (a rounding-level change), and the
    # polish settles its cost to 12 digits, so 1e-9 relative; LM first would end
    # elsewhere and add its iterations.
    p = problem_7dof
    solution, record, calls = swap_search
    lo, hi = p.parameters.internal_bounds()
    moves = series_swaps(p.model.links, p.parameters.free_names)
    exchanged = np.array([o in ("swap", "flip") for o in record.origin])
    rounds = np.unique(record.round[exchanged])
    assert len(rounds) >= 2 and len(rounds) % 2 == 0
    straight, by_method = rounds[0::2], rounds[1::2]
    assert calls == [4] + [int(np.sum(record.round == r)) for r in by_method]
    for a, b in zip(straight, by_method, strict=True):
        assert np.all(record.polished[record.round == a])
        np.testing.assert_array_equal(
            solution.runs.start[record.round == a], solution.runs.start[record.round == b]
        )
    swap = np.flatnonzero([o == "swap" for o in record.origin])
    assert len(moves) == 12 and np.all(record.round[swap[:12]] == straight[0])
    first = p.parameters.to_internal(solution.runs.start[swap[:12]])
    out = _polished(searched_polisher(p), p.parameters, first, lo, hi, p.residual_args)
    np.testing.assert_allclose(solution.runs.cost[swap[:12]], out.cost, rtol=1e-9)


def test_a_swap_round_flips_every_coordinate_its_parent_holds_at_a_bound(problem_7dof, swap_search):
    # Each pair of swap rounds starts from the best end point of the runs before it,
    # and holds one flip per coordinate of that point held at a bound
    # (``bound_flips``), run like the swaps. Physical values and back: 1e-12 of the
    # box width is far inside the tolerance that tells a held coordinate.
    p = problem_7dof
    solution, record, _ = swap_search
    lo, hi = p.parameters.internal_bounds()
    internal = p.parameters.to_internal
    origin = np.array(record.origin)
    rounds = np.unique(record.round[origin == "swap"])
    held = 0
    for r in rounds[0::2]:
        before = np.flatnonzero(record.round < r)
        parent = internal(solution.runs.final[before[np.argmin(solution.runs.cost[before])]])
        expected = bound_flips(parent, lo, hi)
        for pair in (r, r + 1):
            flips = (origin == "flip") & (record.round == pair)
            got = internal(solution.runs.start[flips])
            np.testing.assert_allclose(got, expected, rtol=0, atol=1e-12 * np.max(hi - lo))
        held += len(expected)
    assert held > 0  # 7dof on the demo curve holds some parameters at a bound


def test_the_search_fields_survive_the_json_round_trip(hard_fit, tmp_path):
    path = tmp_path / "fit.json"
    hard_fit.save(path)
    back = FitResult.load(path).multistart
    m = hard_fit.multistart
    assert back.origin == m.origin and back.rounds == m.rounds and back.budget == m.budget
    assert back.confirmations == m.confirmations and back.required == m.required
    np.testing.assert_array_equal(back.polished, m.polished)
    np.testing.assert_array_equal(back.round, m.round)
    np.testing.assert_array_equal(back.root, m.root)
    assert back.optima() == m.optima()


def test_distinct_optima_print_distinct_costs():
    # Optima are grouped within a relative rtol (1e-6) of a group's lowest cost, so
    # adjacent groups differ in the 7th significant digit: 8 digits tell them apart.
    cost = np.array([1.0176712633, 1.0176712633 * (1 + 1.5e-6), 1.0176712633 * (1 + 4e-6)])
    m = Multistart(
        cost=cost,
        status=np.ones(3, int),
        iterations=np.ones(3, int),
        final=np.zeros((3, 1)),
        messages={},
        best_index=0,
        fraction_at_best=1 / 3,
        rtol=BEST_RTOL,
    )
    line = next(x for x in m.summary() if x.startswith("Distinct optima"))
    printed = [part.split(":")[0] for part in line.split("): ", 1)[1].rstrip(".").split(", ")]
    assert len(printed) == 3 and len(set(printed)) == 3, line


def test_the_search_is_a_function_of_the_seed():
    a = fit("4dof", "demo", starts=8, budget=16, seed=5)
    b = fit("4dof", "demo", starts=8, budget=16, seed=5)
    np.testing.assert_array_equal(a.multistart.cost, b.multistart.cost)
    np.testing.assert_array_equal(a.multistart.final, b.multistart.final)
    assert a.multistart.rounds == b.multistart.rounds


def test_rounds_go_on_until_the_budget_when_unconfirmed():
    # 7dof on the demo curve has many optima a few per cent apart: 14 runs do not
    # confirm one, so the search runs 4 + 4 + 4 + 2 (the last round cut to the budget).
    m = fit("7dof", "demo", starts=4, budget=14, seed=1).multistart
    assert not m.confirmed
    searched = np.array([o not in ("swap", "flip") for o in m.origin])
    assert np.sum(searched) == 14 and not np.any(searched[14:])
    assert np.bincount(m.round[searched]).tolist() == [4, 4, 4, 2]
    # The first round is the design, the next moves from its four lineages: each
    # lineage's best end point gets one move. Every second move is a crossover, which
    # starts a lineage of its own.
    assert m.origin[:8] == ("start",) + ("design",) * 3 + ("hop", "cross") * 2
    np.testing.assert_array_equal(m.root[:4], np.arange(4))
    assert set(m.root[[4, 6]].tolist()) <= {0, 1, 2, 3} and m.root[4] != m.root[6]
    np.testing.assert_array_equal(m.root[[5, 7]], [5, 7])
    # Round 1 did not lower the best of round 0 (whose four end points were all
    # polished before round 1, and polishing only lowers a cost), so round 2 begins a
    # new epoch: four more design runs, lineages of their own. The moves of round 3
    # descend from them only, although round 0 holds a lower cost.
    assert m.cost[4:8].min() >= m.cost[:4].min()
    assert m.origin[8:14] == ("design",) * 4 + ("hop", "cross")
    np.testing.assert_array_equal(m.root[8:12], np.arange(8, 12))
    assert m.root[12] in {8, 9, 10, 11} and m.root[13] == 13
    assert m.cost[:4].min() < m.cost[8:12].min()
    assert m.epochs == 2 and "(2 epochs, budget 14 runs" in m.summary()[0]


def test_a_new_epoch_draws_a_new_design():
    problem = build_problem(load("7dof"), datasets.load("demo"))
    first = _epoch_design(problem, 8, 0, 0)
    np.testing.assert_array_equal(first, start_design(problem, 8, 0))
    later = _epoch_design(problem, 8, 0, 3)
    np.testing.assert_array_equal(later, _epoch_design(problem, 8, 0, 3))
    # Not the first design's sequence continued, nor the design of another epoch.
    for other in (first, start_design(problem, 16, 0)[8:], _epoch_design(problem, 8, 0, 5)):
        assert not np.any(np.all(later[:, None, :] == other[None, :, :], axis=-1))


def test_hops_are_dealt_in_passes_from_the_best_lineage():
    # Eight lineages, the best first: 20 hops are one pass over all eight (shares >= 1),
    # one over the four with shares >= 2, two over the two best, then the next cycle.
    root = np.arange(8)
    cost = np.arange(8, 0, -1, dtype=float)  # lineage 7 is the best
    lo, hi = np.zeros(2), np.ones(2)
    _, hop_root = _hops(np.zeros((8, 2)), cost, root, 20, lo, hi, (0, 1))
    best_first = list(range(7, -1, -1))
    cycle = best_first + best_first[:4] + best_first[:2] * 2
    assert sum(HOP_SHARES) == len(cycle)
    assert hop_root.tolist() == cycle + cycle[:4]


def test_an_epochs_hops_descend_from_its_own_lineages_only():
    # Runs 0-9: an earlier epoch (lineages 0-9); runs 10-19: this epoch's design (its
    # own lineages); runs 20-23: the swap runs of the earlier epoch's best (run 3),
    # made during this epoch, with the lowest costs of all but run 3's lineage.
    root = np.concatenate([np.arange(20), np.full(4, 3)])
    cost = np.concatenate([np.full(10, 2.0), np.linspace(1.5, 1.9, 10), np.full(4, 0.5)])
    cost[3] = 1.0
    own = epoch_costs(cost, root, 10)
    np.testing.assert_array_equal(own[10:20], cost[10:20])
    assert np.all(np.isinf(own[:10])) and np.all(np.isinf(own[20:]))
    final = np.arange(root.size, dtype=float)[:, None] * np.ones((1, 2))
    lo, hi = np.full(2, -1e3), np.full(2, 1e3)
    _, hop_root = _hops(final, own, root, 64, lo, hi, (0, 1))
    assert set(hop_root.tolist()) <= set(range(10, 20))
    # With every run's cost, the earlier epoch's lineage 3 would get the most hops.
    _, anyone = _hops(final, cost, root, 64, lo, hi, (0, 1))
    assert np.bincount(anyone).argmax() == 3


def test_every_second_hop_is_a_crossover_of_two_of_the_best_lineages():
    rng = np.random.default_rng(3)
    root = np.concatenate([np.arange(10), rng.integers(0, 10, 30)])
    final = rng.standard_normal((root.size, 6))
    cost = rng.uniform(1.0, 2.0, root.size)
    groups = (np.array([0, 1]), np.array([2, 3]), np.array([4]), np.array([5]))
    lo, hi = np.full(6, -10.0), np.full(6, 10.0)
    hops, hop_root = _hops(final, cost, root, 64, lo, hi, (0, 1))
    u, lineage, labels = _crossovers(hops, hop_root, final, cost, root, groups, 100, (0, 1, 1))
    assert labels == ["hop", "cross"] * 32
    np.testing.assert_array_equal(u[0::2], hops[0::2])
    np.testing.assert_array_equal(lineage[0::2], hop_root[0::2])
    # A crossover's lineage is its own run: index 100 + j in the round starting at 100.
    np.testing.assert_array_equal(lineage[1::2], 100 + np.arange(1, 64, 2))
    best = {}
    for i in np.argsort(cost):
        best.setdefault(int(root[i]), int(i))
    parents = list(best.values())[:HOP_LINEAGES]
    for j in range(1, 64, 2):
        first = best[int(hop_root[j])]

        # Each group comes whole from the hop's lineage best or from one other of the
        # best lineages' end points, and neither gives every group.
        def source(p, g, j=j):
            return np.array_equal(u[j, g], final[p, g])

        seconds = [
            p
            for p in parents
            if p != first
            and all(source(first, g) or source(p, g) for g in groups)
            and any(source(p, g) for g in groups)
            and not all(source(p, g) for g in groups)
        ]
        assert len(seconds) == 1 and not all(source(first, g) for g in groups), j


def test_crossovers_take_whole_links():
    model = load("7dof")
    free = build_problem(model, datasets.load("demo")).parameters.free_names
    groups = link_groups(model.links, free)
    # Masses are fixed by default: one group per link, its stiffness then its damping.
    assert [[free[i] for i in g] for g in groups] == [
        [link.stiffness_name, link.damping_name] for link in model.links
    ]
    rng = np.random.default_rng(0)
    a, b = np.zeros(len(free)), np.ones(len(free))
    for _ in range(200):
        child = crossed(a, b, groups, rng)
        whole = [child[g].min() == child[g].max() for g in groups]
        assert all(whole) and 0 < child.sum() < len(free)


def test_confirmations_count_independent_lineages_not_runs():
    origin = ("start", "design", "design", "extra", "hop", "hop", "hop")
    root = np.array([0, 1, 2, 3, 1, 1, 3])
    rounds = np.array([0, 0, 0, 0, 1, 1, 1])  # one epoch
    # The best (1.0) is reached by lineage 1 twice and by the extra start's lineage.
    cost = np.array([2.0, 1.0, 1.5, 1.2, 1.0, 1.0 + 0.5 * BEST_RTOL, 1.0])
    assert count_confirmations(cost, origin, root, rounds, BEST_RTOL) == 1
    cost[0] = 1.0  # and now by the starting set's lineage too
    assert count_confirmations(cost, origin, root, rounds, BEST_RTOL) == 2
    cost[2] = 1.0 + 2 * BEST_RTOL  # just outside the tolerance
    assert count_confirmations(cost, origin, root, rounds, BEST_RTOL) == 2
    # A crossover (two parents) starts a lineage that confirms nothing in an epoch
    # whose own lineages reached the best, nor do its hops.
    origin += ("cross", "hop")
    root = np.append(root, [7, 7])
    rounds = np.append(rounds, [2, 3])
    cost = np.append(cost, [1.0, 1.0])
    assert count_confirmations(cost, origin, root, rounds, BEST_RTOL) == 2


def test_an_epoch_reached_by_its_crossovers_only_is_one_path():
    # Epoch 0: rounds 0-1, lineages 0 and 1; epoch 1: rounds 2-3, lineages 4 and 5.
    origin = ("start", "design", "cross", "hop", "design", "design", "cross", "cross", "hop")
    root = np.array([0, 1, 2, 2, 4, 5, 6, 7, 7])
    rounds = np.array([0, 0, 1, 1, 2, 2, 3, 3, 3])
    cost = np.array([1.0, 2.0, 3.0, 3.0, 2.0, 2.0, 1.0, 1.0, 1.0])
    # Lineage 0, and epoch 1 by its crossovers (two of them: one path).
    assert count_confirmations(cost, origin, root, rounds, BEST_RTOL) == 2
    # Epoch 0's crossover adds nothing where epoch 0's lineage 0 reached the best.
    cost[2] = 1.0
    assert count_confirmations(cost, origin, root, rounds, BEST_RTOL) == 2
    # Once an independent lineage of epoch 1 reaches it, its crossovers count no more.
    cost[4] = 1.0
    assert count_confirmations(cost, origin, root, rounds, BEST_RTOL) == 2
    cost[5] = 1.0
    assert count_confirmations(cost, origin, root, rounds, BEST_RTOL) == 3
    # A search without rounds (an old file) is one epoch.
    assert count_confirmations(cost, origin, root, None, BEST_RTOL) == 3
    cost[[4, 5]] = 2.0
    assert count_confirmations(cost, origin, root, None, BEST_RTOL) == 1


def test_hops_perturb_the_best_end_point_of_each_of_the_best_lineages():
    rng = np.random.default_rng(0)
    lineages, n = 12, 3
    root = np.concatenate([np.arange(lineages), rng.integers(0, lineages, 40)])
    final = rng.standard_normal((root.size, n))
    cost = rng.uniform(1.0, 2.0, root.size)
    cost[5] = np.nan  # a failed run is never a parent
    lo, hi = np.full(n, -10.0), np.array([10.0, 20.0, 40.0])
    starts, hop_root = _hops(final, cost, root, 4096, lo, hi, (0, 1))
    best_of = {}
    for i in np.argsort(np.where(np.isfinite(cost), cost, np.inf)):
        if np.isfinite(cost[i]):
            best_of.setdefault(int(root[i]), int(i))
    parents = list(best_of.values())[:HOP_LINEAGES]
    assert sorted(set(hop_root.tolist())) == sorted(int(root[i]) for i in parents)
    for parent, share in zip(parents, HOP_SHARES, strict=True):
        mine = hop_root == root[parent]
        # 4096 hops dealt in cycles of sum(HOP_SHARES) = 16: exactly the share.
        assert mine.sum() == 4096 * share // sum(HOP_SHARES)
        steps = starts[mine] - final[parent]
        # k Gaussian steps per coordinate (k >= 256): the sample SD is within 4.5 of
        # its standard errors (1 / sqrt(2 k) <= 4.4 %) of HOP_SCALE times the width.
        k = int(mine.sum())
        np.testing.assert_allclose(
            steps.std(axis=0), HOP_SCALE * (hi - lo), rtol=4.5 / np.sqrt(2 * k)
        )
        assert np.all(np.abs(steps.mean(axis=0)) < 4.5 * HOP_SCALE * (hi - lo) / np.sqrt(k))
    again, _ = _hops(final, cost, root, 4096, lo, hi, (0, 1))
    np.testing.assert_array_equal(starts, again)


class Clock:
    """A stand-in for ``time`` in ``_search``: each reading is one second after the last."""

    def __init__(self):
        self.now = -1.0

    def perf_counter(self) -> float:
        self.now += 1.0
        return self.now


def test_a_search_its_time_budget_ends_is_the_search_of_the_runs_it_made(
    hard_fit, monkeypatch, tmp_path
):
    # The clock reads 0 s at the start and one second more after each round, so a time
    # budget of 1.5 s ends the search after its second round, 16 runs; the swap rounds
    # run after it, as after a budget of runs. A budget of 16 runs gives the same runs.
    monkeypatch.setattr(_search, "time", Clock())
    timed = fit("7dof", "demo", starts=8, budget_s=1.5, seed=3)
    m = timed.multistart
    assert m.timed_out and m.budget is None and m.budget_s == 1.5 and not m.confirmed
    assert m.budgeted_runs == 16 and set(m.origin[16:]) <= {"swap", "flip"}
    again = fit("7dof", "demo", starts=8, budget=16, seed=3).multistart
    assert m.origin == again.origin and not again.timed_out
    np.testing.assert_array_equal(m.cost, again.cost)
    np.testing.assert_array_equal(m.final, again.final)
    assert "budget 1.5 s, seed 3" in m.summary(3)[0]
    assert "a budget of 16 runs with seed 3 repeats it exactly" in m.summary(3)[1]
    path = tmp_path / "fit.json"
    timed.save(path)
    back = FitResult.load(path).multistart
    assert (back.budget, back.budget_s, back.timed_out) == (None, 1.5, True)
    # Given both, the search stops at whichever ends first: here the runs.
    both = fit("7dof", "demo", starts=8, budget=8, budget_s=1e6, seed=3).multistart
    assert not both.timed_out and both.budget == 8 and both.budget_s == 1e6
    np.testing.assert_array_equal(both.cost, hard_fit.multistart.cost)
    assert "budget 8 runs or 1e+06 s" in both.summary()[0]


def test_a_time_budget_drives_the_progress_in_seconds(monkeypatch):
    monkeypatch.setattr(_search, "time", Clock())
    calls = []
    fit(
        "2dof",
        "synthetic_2dof",
        starts=4,
        budget_s=2.5,
        seed=0,
        progress=lambda *a: calls.append(a),
    )
    # One reading at the start; per round one for the progress, one for the budget.
    # The first round confirms the best (2dof on its own curve) at 2 s; its swap rounds
    # then read 3 s and more, past the budget: the bar is full from there on.
    stage, spent, total = calls[0]
    assert stage.endswith(", 4 runs, seconds") and (spent, total) == (1, 3)
    assert len(calls) > 1 and [c[1] for c in calls[1:]] == [3] * (len(calls) - 1)
    # A round that confirms the best as the time runs out: the confirmation ended it.
    m = fit("2dof", "synthetic_2dof", starts=4, budget_s=0.5, seed=0).multistart
    assert m.confirmed and not m.timed_out and m.budgeted_runs == 4
    assert "time budget" not in " ".join(m.summary())


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"starts": 0}, "starts must be at least 1"),
        ({"starts": 8, "budget": 4}, "smaller than one round"),
        ({"budget_s": 0}, "budget_s must be a positive number of seconds"),
        ({"budget_s": -1.0}, "budget_s must be a positive number of seconds"),
        ({"budget_s": float("nan")}, "budget_s must be a positive number of seconds"),
        ({"budget_s": "60"}, "budget_s must be a positive number of seconds"),
        ({"budget_s": True}, "budget_s must be a positive number of seconds"),
        ({"budget_s": 10**400}, "budget_s must be a positive number of seconds"),
        ({"starts": 1, "budget_s": 60}, "budget_s needs at least 2 starts per round"),
    ],
)
def test_bad_search_settings_are_one_clear_error(kwargs, message):
    with pytest.raises(FitError, match=message):
        fit("2dof", "synthetic_2dof", **kwargs)


def fresh_residual_and_jacobian(problem, u):
    both = residual_and_jacobian(problem.residual_function, problem.parameters.layout)
    r, jac = both(jnp.asarray(u), problem.parameters.base_values(), problem.residual_args)
    return np.asarray(r), np.asarray(jac)


def test_the_best_runs_residual_and_jacobian_are_those_at_its_polished_end_point(problem_7dof):
    # The result's residual and Jacobian come from the engine's end state (the LM run's,
    # replaced by the polish's where it polished), not from an evaluation of their own.
    # LM capped at 15 iterations stops far from the optimum, so the polish moves the
    # best end point well away from where LM left it: an r or J left from LM's end
    # point would differ from those at the result's point by far more than rounding.
    p = problem_7dof
    options = LMOptions(max_iterations=15, lanes=4)
    solution, record = search(
        p, starts=4, budget=4, seed=0, method="lm", options=options, swaps=False
    )
    best = int(np.argmin(solution.runs.cost))
    assert record.polished[best]
    lm_only = minimize(
        p.residual_function,
        p.parameters,
        starts=solution.runs.start[best : best + 1],
        options=options,
        args=p.residual_args,
    )
    moved = np.abs(p.parameters.to_internal(lm_only.runs.final[0]) - solution.internal)
    assert np.max(moved) > 1e-3
    r, jac = fresh_residual_and_jacobian(p, solution.internal)
    # Same arithmetic compiled in another program: equal to rounding (~1e-13 relative
    # for these complex solves); 1e-9 is far below the change of a 1e-3 step.
    np.testing.assert_allclose(solution.residual, r, rtol=1e-9, atol=1e-9 * np.abs(r).max())
    np.testing.assert_allclose(solution.jacobian, jac, rtol=1e-9, atol=1e-9 * np.abs(jac).max())
    assert solution.cost == pytest.approx(float(r @ r), rel=1e-12)
    # The engine's cost is the same sum of squares of the same r, summed in XLA's order.
    assert solution.cost == pytest.approx(solution.runs.cost[best], rel=1e-14)


@pytest.mark.parametrize("method", ["lm", "lmfit", "scipy"])
def test_every_method_returns_the_residual_and_jacobian_at_its_best_point(method):
    parameters = Parameters((Parameter("A", 1.0), Parameter("k", 0.5), Parameter("c", 0.0)))
    starts = np.array([[1.0, 0.5, 0.0], [3.0, 2.0, 1.0]])
    m = minimize(decay, parameters, starts=starts, method=method, args=ARGS)
    both = residual_and_jacobian(decay, parameters.layout)
    r, jac = (np.asarray(a) for a in both(jnp.asarray(m.internal), parameters.base_values(), ARGS))
    np.testing.assert_allclose(m.residual, r, rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(m.jacobian, jac, rtol=1e-12, atol=1e-14)
    assert m.cost == pytest.approx(float(r @ r), rel=1e-12)
