"""``minimize``: one interface over every least-squares method of seatfit.

``residual(values (P,), *args) -> (N,)`` is a JAX function of the physical values of
all parameters (in ``parameters`` order). Methods:

- ``lm``: seatfit's Levenberg-Marquardt (``_levenberg_marquardt.py``), every start in
  one compiled call, a few lanes side by side (``LMOptions.lanes``);
- ``secant``: trust-region steps on ``J^T J + S``, ``S`` by the structured secant
  update of Dennis, Gay and Welsch (NL2SOL's model of the residual curvature;
  ``_trust_region.py``, ``_curvature.py``), scheduled in lanes as ``lm``; of
  :class:`LMOptions` it uses the tolerances, ``max_iterations``, ``jacobian`` and
  ``lanes``. On curves that no model fits exactly its runs end lower than LM's and
  reach the iteration cap less often (``docs/search-history.md``);
- ``lmfit``: ``lmfit.minimize(method="leastsq")`` on the free parameters in physical
  units with their bounds and the exact JAX Jacobian as ``Dfun`` (the lmfit result is
  kept as ``Minimization.native`` for ``lmfit.fit_report``, and its Minimizer as
  ``native.minimizer`` for ``lmfit.conf_interval(native.minimizer, native)``);
- ``scipy``: ``scipy.optimize.least_squares(method="trf")`` in internal coordinates,
  with the internal bounds and the exact Jacobian;
- ``de``: ``scipy.optimize.differential_evolution`` on the cost over the internal
  box (finite bounds needed), seeded, then polished by ``lm``.

The covariance of the internal coordinates is ``s^2 (J^T J)^-1`` with
``s^2 = RSS / (N - n_free)``, computed from the SVD with infinite variance along
directions the Jacobian cannot see (see ``_identifiability.internal_covariance``).
"""

from __future__ import annotations

import threading
from dataclasses import dataclass, replace
from functools import lru_cache
from typing import NamedTuple

import jax
import numpy as np

from seatfit._errors import FitError
from seatfit.fitting._identifiability import internal_covariance
from seatfit.fitting._levenberg_marquardt import LMOptions, compiled_lm, residual_and_jacobian
from seatfit.fitting._parameters import Parameters, expand
from seatfit.fitting._trust_region import compiled_trust_region
from seatfit.results import _status

METHODS = ("lm", "secant", "lmfit", "scipy", "de")


@dataclass(frozen=True)
class Runs:
    """Every start of a minimisation: physical start and final values of the free
    parameters (S, n_free), final cost (S,) (RSS), iterations (S,), status codes (S,)."""

    start: np.ndarray
    final: np.ndarray
    cost: np.ndarray
    iterations: np.ndarray
    status: np.ndarray

    @staticmethod
    def message(status: int) -> str:
        return _status.status_message(status)

    def fraction_at_best(self, rtol: float = 1e-6) -> float:
        """Share of starts whose cost is within ``rtol`` (relative) of the best."""
        best = np.min(np.where(np.isfinite(self.cost), self.cost, np.inf))
        return float(np.mean(self.cost <= best * (1.0 + rtol)))


class Ends(NamedTuple):
    """Where every start of a method ended, in internal coordinates (S starts, n free
    parameters, N residuals): ``u`` (S, n), ``cost`` (S,) (RSS), ``iterations`` (S,),
    ``status`` (S,), and the residual ``r`` (S, N) and Jacobian d r / d u ``jac``
    (S, N, n) at ``u``, as the method evaluated them (so the best start's uncertainty
    needs no evaluation, nor a compilation, of its own)."""

    u: np.ndarray
    cost: np.ndarray
    iterations: np.ndarray
    status: np.ndarray
    r: np.ndarray
    jac: np.ndarray


@dataclass(frozen=True)
class Minimization:
    """The best run of a minimisation, with its uncertainty and every run."""

    parameters: Parameters
    values: dict[str, float]
    internal: np.ndarray
    cost: float
    residual: np.ndarray
    jacobian: np.ndarray
    covariance: np.ndarray
    correlation: np.ndarray
    success: bool
    status: int
    message: str
    method: str
    iterations: int
    runs: Runs
    native: object = None


def minimize(
    residual,
    parameters: Parameters,
    *,
    method: str = "lm",
    starts=None,
    options: LMOptions | None = None,
    args: tuple = (),
    seed: int = 0,
    progress=None,
) -> Minimization:
    """Minimise ``||residual(values, *args)||^2`` over the free ``parameters``.

    ``starts``: ``None`` (start from the parameters' values) or (S, n_free) physical
    values of the free parameters, one row per start. ``progress(done, total)`` is
    called as starts finish; with it, ``lm`` solves the starts in chunks of
    :data:`PROGRESS_CHUNK` (one compiled shape) instead of all in one call.
    """
    check_method(method)
    if parameters.n_free == 0:
        raise FitError("no free parameter: nothing to fit", fix="set vary=True on some")
    options = options or LMOptions()
    args = tuple(args)
    start = (
        parameters.to_internal()[None]
        if starts is None
        else parameters.to_internal(np.atleast_2d(np.asarray(starts, dtype=np.float64)))
    )
    lo, hi = parameters.internal_bounds()
    start = np.clip(start, lo, hi)
    ends, native = run_method(
        method, residual, parameters, start, lo, hi, options, args, seed, progress
    )
    return assemble(parameters, start, ends, method, native)


def check_method(method: str) -> None:
    """A method name that is not one of :data:`METHODS` is a user mistake (FitError)."""
    if method not in METHODS:
        raise FitError(f"unknown method '{method}'", fix=f"use one of: {', '.join(METHODS)}")


def run_method(method, residual, parameters, start, lo, hi, options, args, seed, progress=None):
    """Every start (S, n_free internal, inside the box) through ``method``: its
    :class:`Ends` and the native result."""
    check_method(method)
    run = {
        "lm": _run_lm,
        "secant": _run_secant,
        "lmfit": _run_lmfit,
        "scipy": _run_scipy,
        "de": _run_de,
    }[method]
    return run(residual, parameters, start, lo, hi, options, args, seed, progress or _silent)


#: Starts per compiled call when progress is shown: each call waits for its slowest
#: start, so a chunk spans several lane refills (4 x the default 8 lanes).
PROGRESS_CHUNK = 32


#: One engine run at a time per process: two at once, from two threads, hang in XLA's
#: CPU runtime (jax 0.10.2); the engine uses one core anyway (``_workers.py``).
ENGINE_LOCK = threading.Lock()


def _silent(done: int, total: int) -> None:
    return None


def _run_lm(residual, parameters, start, lo, hi, options, args, seed, progress):
    run = compiled_lm(residual, parameters.layout, options)
    return _run_compiled(run, parameters, start, lo, hi, args, progress), None


def _run_secant(residual, parameters, start, lo, hi, options, args, seed, progress):
    run = compiled_trust_region(residual, parameters.layout, options, "secant")
    return _run_compiled(run, parameters, start, lo, hi, args, progress), None


def _run_compiled(run, parameters, start, lo, hi, args, progress) -> Ends:
    """Every start through a compiled engine ``run`` (``compiled_lm``'s signature)."""
    base = parameters.base_values()
    total = len(start)
    if progress is _silent:
        chunks = [start]
    else:
        # Pad the last chunk so every call has one shape. A NaN start stops before any
        # step (NOT_FINITE), so a padding row costs one residual and Jacobian, not a run.
        padding = np.full((-total % PROGRESS_CHUNK, start.shape[1]), np.nan)
        padded = np.concatenate([start, padding])
        chunks = np.split(padded, len(padded) // PROGRESS_CHUNK)
    parts = []
    for chunk in chunks:
        with ENGINE_LOCK:
            result = run(chunk, base, lo, hi, args)
            parts.append(
                [
                    np.asarray(a)
                    for a in (
                        result.u,
                        result.cost,
                        result.iterations,
                        result.status,
                        result.r,
                        result.jac,
                    )
                ]
            )
        progress(min(sum(len(p[0]) for p in parts), total), total)
    return Ends(*(np.concatenate(a)[:total] for a in zip(*parts, strict=True)))


@lru_cache(maxsize=128)
def _compiled_residual_and_jacobian(residual, layout, jacobian: str):
    return jax.jit(residual_and_jacobian(residual, layout, jacobian))


def _numpy_functions(residual, parameters, args, options):
    both = _compiled_residual_and_jacobian(residual, parameters.layout, options.jacobian)
    base = parameters.base_values()

    def r_and_j(u):
        r, j = both(np.asarray(u, dtype=np.float64), base, args)
        return np.asarray(r), np.asarray(j)

    return r_and_j


def _run_lmfit(residual, parameters, start, lo, hi, options, args, seed, progress):
    import lmfit

    r_and_j = _numpy_functions(residual, parameters, args, options)
    free = parameters.free_names
    log = np.asarray(parameters.layout.log_free)

    def internal(params):
        physical = np.array([params[_lmfit_name(n)].value for n in free])
        return np.where(log, np.log(np.where(log, physical, 1.0)), physical)

    def fcn(params):
        return r_and_j(internal(params))[0]

    def dfun(params):
        u = internal(params)
        # d r / d p = d r / d u * d u / d p, with d u / d p = 1 / p for log parameters.
        return r_and_j(u)[1] / np.where(log, np.exp(u), 1.0)

    finals, costs, iterations, status, natives, ends_at = [], [], [], [], [], []
    for u0 in start:
        params = lmfit.Parameters()
        for name, value in zip(free, parameters.free_physical(u0), strict=True):
            p = parameters[name]
            params.add(_lmfit_name(name), value=float(value), min=p.lower, max=p.upper)
        minimizer = lmfit.Minimizer(fcn, params, max_nfev=options.max_iterations * (len(free) + 1))
        out = minimizer.minimize(
            method="leastsq",
            Dfun=dfun,
            ftol=max(options.ftol, 1e-15),
            xtol=max(options.xtol, 1e-15),
            gtol=max(options.gtol, 0.0),
        )
        # lmfit.conf_interval(minimizer, result) needs the Minimizer too.
        out.minimizer = minimizer
        u = internal(out.params)
        r, jac = r_and_j(u)
        finals.append(u)
        costs.append(float(r @ r))
        iterations.append(int(out.nfev))
        status.append(_MINPACK_STATUS.get(int(out.ier), _status.NO_PROGRESS))
        natives.append(out)
        ends_at.append((r, jac))
        progress(len(finals), len(start))
    best = int(np.argmin(costs))
    return _ends(finals, costs, iterations, status, ends_at), natives[best]


def _ends(finals, costs, iterations, status, evaluated) -> Ends:
    """:class:`Ends` from per-start lists; ``evaluated``: (r, jac) at each final point."""
    r, jac = zip(*evaluated, strict=True)
    return Ends(
        np.array(finals),
        np.array(costs),
        np.array(iterations),
        np.array(status),
        np.stack(r),
        np.stack(jac),
    )


def _lmfit_name(name: str) -> str:
    return name if name.isidentifier() else "p_" + "".join(c if c.isalnum() else "_" for c in name)


#: MINPACK ``info`` codes (lmfit's ``ier``) to seatfit status codes.
_MINPACK_STATUS = {
    1: _status.FTOL,
    2: _status.XTOL,
    3: _status.FTOL,
    4: _status.GTOL,
    5: _status.MAX_ITERATIONS,
}
#: scipy.optimize.least_squares ``status`` to seatfit status codes.
_SCIPY_STATUS = {
    0: _status.MAX_ITERATIONS,
    1: _status.GTOL,
    2: _status.FTOL,
    3: _status.XTOL,
    4: _status.FTOL,
}


def _run_scipy(residual, parameters, start, lo, hi, options, args, seed, progress):
    import scipy.optimize

    r_and_j = _numpy_functions(residual, parameters, args, options)
    finals, costs, iterations, status, ends_at = [], [], [], [], []
    for u0 in start:
        out = scipy.optimize.least_squares(
            lambda u: r_and_j(u)[0],
            u0,
            jac=lambda u: r_and_j(u)[1],
            bounds=(lo, hi),
            method="trf",
            x_scale="jac",
            ftol=max(options.ftol, 1e-15),
            xtol=max(options.xtol, 1e-15),
            gtol=max(options.gtol, 1e-15),
            max_nfev=options.max_iterations,
        )
        # ``out.jac`` is least_squares' "modified" Jacobian: evaluate the exact one.
        r, jac = r_and_j(out.x)
        finals.append(out.x)
        costs.append(float(r @ r))
        iterations.append(int(out.nfev))
        status.append(_SCIPY_STATUS.get(int(out.status), _status.NO_PROGRESS))
        ends_at.append((r, jac))
        progress(len(finals), len(start))
    return _ends(finals, costs, iterations, status, ends_at), None


def _run_de(residual, parameters, start, lo, hi, options, args, seed, progress):
    import scipy.optimize

    if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))):
        raise FitError("method 'de' searches a box: every free parameter needs finite bounds")
    layout, base = parameters.layout, parameters.base_values()

    @jax.jit
    def costs(u_batch):
        r = jax.vmap(lambda u: residual(expand(layout, u, base), *args))(u_batch)
        return jax.numpy.sum(r * r, axis=1)

    found = scipy.optimize.differential_evolution(
        lambda u: np.asarray(costs(np.asarray(u).T)),
        list(zip(lo, hi, strict=True)),
        vectorized=True,
        updating="deferred",
        seed=seed,
        polish=False,
        init="sobol",
        tol=1e-8,
        maxiter=300,
    )
    ends, _ = _run_lm(residual, parameters, found.x[None], lo, hi, options, args, seed, _silent)
    progress(1, 1)
    return ends._replace(iterations=ends.iterations + found.nit), found


def assemble(parameters, start, ends: Ends, method, native) -> Minimization:
    """The :class:`Minimization` of the lowest-cost end of ``ends`` (starts ``start``
    (S, n_free internal)): its values, uncertainty (from the residual and Jacobian the
    method left there) and every run."""
    u, cost, iterations, status = ends.u, ends.cost, ends.iterations, ends.status
    finite = np.where(np.isfinite(cost), cost, np.inf)
    best = int(np.argmin(finite))
    r, jac = np.asarray(ends.r[best], np.float64), np.asarray(ends.jac[best], np.float64)
    n_data, n_free = jac.shape
    rss = float(r @ r)
    sigma2 = rss / (n_data - n_free) if n_data > n_free else np.inf
    if np.all(np.isfinite(jac)) and np.isfinite(rss):
        cov = internal_covariance(jac, sigma2)
    else:
        # No start gave a finite residual: no covariance; the status says why.
        cov = np.full((n_free, n_free), np.nan)
    se = np.sqrt(np.diag(cov))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se, se)
    physical = np.asarray(parameters.to_physical(u[best]))
    values = dict(zip(parameters.names, (float(x) for x in physical), strict=True))
    g = parameters.transform_jacobian(u[best])
    with np.errstate(invalid="ignore"):
        stderr = np.sqrt(np.nansum((g**2) * se[None, :] ** 2, axis=1))
    stderr = np.where(np.any((g != 0) & ~np.isfinite(se)[None, :], axis=1), np.inf, stderr)
    fitted = Parameters(
        tuple(
            # exp(log(bound)) can miss the bound by a rounding error: clip it back in.
            replace(
                p,
                value=min(max(values[p.name], p.lower), p.upper) if p.free else values[p.name],
                stderr=float(s) if (p.free or p.tie) else None,
            )
            for p, s in zip(parameters, stderr, strict=True)
        )
    )
    code = int(status[best])
    return Minimization(
        parameters=fitted,
        values=values,
        internal=np.asarray(u[best]),
        cost=rss,
        residual=r,
        jacobian=jac,
        covariance=cov,
        correlation=corr,
        success=code in _status.CONVERGED,
        status=code,
        message=_status.status_message(code),
        method=method,
        iterations=int(iterations[best]),
        runs=Runs(
            start=parameters.free_physical(start),
            final=parameters.free_physical(u),
            cost=np.asarray(cost, float),
            iterations=np.asarray(iterations, int),
            status=np.asarray(status, int),
        ),
        native=native,
    )
