"""The state of Levenberg-Marquardt runs and their scheduling over lanes.

The compiled loop holds ``L = min(lanes, S)`` lanes, each running one start; the lanes
make their iterations together (vmapped). An iteration evaluates the residual and
Jacobian once per lane, at the point the lane's phase asks for: its start point, a
trial step or a refinement step (``_levenberg_marquardt.py``), so the compiled loop
holds that evaluation once. When a lane's start stops, its state is stored in the
start's own output slot and the lane takes the next pending start (a state without
evaluation, :attr:`_Loop.init`); the loop ends when every start is stored. Starts need
very different numbers of iterations, so one vmapped loop over all ``S`` starts, which
runs until the slowest one stops, would pay ``S`` times the longest run; the lanes pay
about the sum of the runs, plus the tail where fewer than ``L`` starts are left. A
stopped start's state is frozen explicitly (:func:`frozen`), so a lane that has nothing
left to run changes nothing, and a start's result and iteration count are its own: at
a given ``L`` they do not depend on which starts run beside it, bit for bit. (XLA may
sum in another order for another batch width, so another ``L`` can differ by
rounding.)
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import jax
import jax.numpy as jnp

from seatfit.results import _status


class LMState(NamedTuple):
    """Loop state of one start (n free parameters, N residuals)."""

    u: jax.Array  # (n,) internal coordinates
    r: jax.Array  # (N,) residual at u
    jac: jax.Array  # (N, n) d r / d u at u
    cost: jax.Array  # () ||r||^2
    scale: jax.Array  # (n,) D
    damping: jax.Array  # () lam
    radius: jax.Array  # () trust radius for ||D h|| ("trust-region")
    nu: jax.Array  # () Nielsen's growth factor
    iterations: jax.Array  # () trial steps made
    njev: jax.Array  # () Jacobians kept (accepted points, start included)
    restarts: jax.Array  # () restarts left
    status: jax.Array  # () status code, RUNNING while going (refinement included)
    phase: jax.Array  # () what the next evaluation is for (``_levenberg_marquardt.py``)
    stopped: jax.Array  # () the LM steps' stopping code, reported after refinement
    correction: jax.Array  # (n,) refinement: the step that led to the current point
    refined: jax.Array  # () refinement steps made
    kept_u: jax.Array  # (n,) refinement: the last point kept, and below its r, J, cost
    kept_r: jax.Array  # (N,)
    kept_jac: jax.Array  # (N, n)
    kept_cost: jax.Array  # ()


class LMResult(NamedTuple):
    """Final state of every start, batched along the first axis (S, ...)."""

    u: jax.Array  # (S, n)
    r: jax.Array  # (S, N)
    jac: jax.Array  # (S, N, n)
    cost: jax.Array  # (S,)
    iterations: jax.Array  # (S,)
    njev: jax.Array  # (S,)
    status: jax.Array  # (S,)


class _Loop(NamedTuple):
    """The per-start pieces of an engine, for one problem (shapes of one start).

    The state has at least the fields of :class:`LMResult` (one start's); ``status``
    is RUNNING until the start's result is final."""

    init: Callable  # u0 (n,) -> state that evaluates the (clipped) start point next
    iterate: Callable  # state -> state after one evaluation; a stopped state is kept


def frozen(state, new):
    """``new``, except that a state that has stopped (status not RUNNING) is kept:
    its lane may iterate on beside lanes that are still running."""
    keep = state.status != _status.RUNNING
    return jax.tree.map(lambda old, nw: jnp.where(keep, old, nw), state, new)


def _result(st: LMState) -> LMResult:
    return LMResult(st.u, st.r, st.jac, st.cost, st.iterations, st.njev, st.status)


def _at(tree, index):
    return jax.tree.map(lambda a: jax.lax.dynamic_index_in_dim(a, index, keepdims=False), tree)


def _set(tree, index, value):
    # A dynamic update slice, done in place in the loop (``.at[].set`` is a scatter).
    return jax.tree.map(
        lambda a, b: jax.lax.dynamic_update_index_in_dim(a, b, index, 0), tree, value
    )


def _scheduled(loop: _Loop, u0, lanes: int, count=None) -> LMResult:
    """Every start of ``u0`` (S, n) through ``loop``, ``min(lanes, S)`` at a time; with
    ``count`` (traced), only the first ``count``: the slots after them keep zeros. One
    compiled shape then serves calls of any number of starts up to S, without running
    filler starts.

    The lanes iterate together (vmapped); a lane whose start stopped is refilled one
    lane at a time, outside the vmap: its state is stored in its slot of the output
    and the next pending start's initial state takes the lane (evaluated by the next
    iteration, beside the other lanes' steps).
    """
    total = u0.shape[0]
    width = min(lanes, total)
    # Starts to run; a lane's slot of ``total`` means it runs none.
    runs = total if count is None else jnp.minimum(count, total)

    def zeros(rows):
        shapes = jax.eval_shape(loop.init, u0[0])
        return jax.tree.map(lambda a: jnp.zeros((rows, *a.shape), a.dtype), shapes)

    # Every lane starts empty and every slot of a start that runs is written once, so
    # the zeros show only in the slots after ``count``.
    idle = zeros(width)
    out = _result(zeros(total))

    # carry: (lane states (L, ...), slot (L,), pending (), out (S, ...)); slot[k] is
    # the start lane k runs (``total``: none), pending the next start to hand out.

    def waiting(carry):
        state, slot, pending, _ = carry
        stopped = state.status != _status.RUNNING
        return jnp.where(slot < total, stopped, pending < runs)

    def refill_one(carry):
        state, slot, pending, out = carry
        k = jnp.argmax(waiting(carry))
        lane = _at(state, k)
        out = jax.lax.cond(
            slot[k] < total,
            lambda out: _set(out, slot[k], _result(lane)),
            lambda out: out,
            out,
        )
        more = pending < runs
        lane = jax.lax.cond(
            more, lambda: loop.init(u0[jnp.minimum(pending, total - 1)]), lambda: lane
        )
        state = _set(state, k, lane)
        slot = _set(slot, k, jnp.where(more, pending, total))
        return state, slot, pending + more, out

    def refill(carry):
        return jax.lax.while_loop(lambda c: jnp.any(waiting(c)), refill_one, carry)

    def body(carry):
        # Refill first, so the first iteration fills the empty lanes (one copy of the
        # refill in the compiled code); after the last start is stored, the lanes make
        # one more (frozen) iteration before the loop ends.
        carry = jax.lax.cond(jnp.any(waiting(carry)), refill, lambda c: c, carry)
        state, slot, pending, out = carry
        return jax.vmap(loop.iterate)(state), slot, pending, out

    def going(carry):
        _, slot, pending, _ = carry
        return jnp.any(slot < total) | (pending < runs)

    carry = (idle, jnp.full(width, total), jnp.asarray(0), out)
    return jax.lax.while_loop(going, body, carry)[3]
