"""NIST StRD nonlinear regression: the generic engine against certified results.

The 27 problems are read from ``../shared/nist_strd/*.dat`` (next to the repository):
model, starting values, certified values and standard deviations, certified residual
sum of squares and data all come from the files; only the model formulas are written
here, in JAX, from the formula text in each file.

Agreement is measured as the log relative error ``LRE = -log10(|est - cert| / |cert|)``
(number of matching significant digits), minimised over the parameters. Both NIST
starts of a problem go through ``minimize`` in one vmapped call with the engine's
default options; problems sharing a formula and a data size share the compiled code.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import jax.numpy as jnp
import numpy as np
import pytest

from seatfit.fitting import Parameter, Parameters, minimize
from seatfit.results._status import CONVERGED

NIST_DIR = Path(__file__).resolve().parents[2] / "shared" / "nist_strd"
EPS = float(np.finfo(np.float64).eps)


# -- model formulas (from the "Model:" block of each file) ------------------------
def _misra1a(b, x):  # Misra1a, BoxBOD: y = b1*(1-exp[-b2*x])
    return b[0] * (1 - jnp.exp(-b[1] * x))


def _chwirut(b, x):  # y = exp[-b1*x]/(b2+b3*x)
    return jnp.exp(-b[0] * x) / (b[1] + b[2] * x)


def _gauss(b, x):  # y = b1*exp(-b2*x) + b3*exp(-(x-b4)**2/b5**2) + b6*exp(-(x-b7)**2/b8**2)
    return (
        b[0] * jnp.exp(-b[1] * x)
        + b[2] * jnp.exp(-((x - b[3]) ** 2) / b[4] ** 2)
        + b[5] * jnp.exp(-((x - b[6]) ** 2) / b[7] ** 2)
    )


def _lanczos(b, x):  # y = b1*exp(-b2*x) + b3*exp(-b4*x) + b5*exp(-b6*x)
    return b[0] * jnp.exp(-b[1] * x) + b[2] * jnp.exp(-b[3] * x) + b[4] * jnp.exp(-b[5] * x)


def _cubic_cubic(b, x):  # Hahn1, Thurber
    return (b[0] + b[1] * x + b[2] * x**2 + b[3] * x**3) / (
        1 + b[4] * x + b[5] * x**2 + b[6] * x**3
    )


def _enso(b, x):
    w = 2 * jnp.pi * x
    return (
        b[0]
        + b[1] * jnp.cos(w / 12)
        + b[2] * jnp.sin(w / 12)
        + b[4] * jnp.cos(w / b[3])
        + b[5] * jnp.sin(w / b[3])
        + b[7] * jnp.cos(w / b[6])
        + b[8] * jnp.sin(w / b[6])
    )


MODELS = {
    "Bennett5": lambda b, x: b[0] * (b[1] + x) ** (-1 / b[2]),
    "BoxBOD": _misra1a,
    "Chwirut1": _chwirut,
    "Chwirut2": _chwirut,
    "DanWood": lambda b, x: b[0] * x ** b[1],
    "ENSO": _enso,
    "Eckerle4": lambda b, x: (b[0] / b[1]) * jnp.exp(-0.5 * ((x - b[2]) / b[1]) ** 2),
    "Gauss1": _gauss,
    "Gauss2": _gauss,
    "Gauss3": _gauss,
    "Hahn1": _cubic_cubic,
    "Kirby2": lambda b, x: (b[0] + b[1] * x + b[2] * x**2) / (1 + b[3] * x + b[4] * x**2),
    "Lanczos1": _lanczos,
    "Lanczos2": _lanczos,
    "Lanczos3": _lanczos,
    "MGH09": lambda b, x: b[0] * (x**2 + x * b[1]) / (x**2 + x * b[2] + b[3]),
    "MGH10": lambda b, x: b[0] * jnp.exp(b[1] / (x + b[2])),
    "MGH17": lambda b, x: b[0] + b[1] * jnp.exp(-x * b[3]) + b[2] * jnp.exp(-x * b[4]),
    "Misra1a": _misra1a,
    "Misra1b": lambda b, x: b[0] * (1 - (1 + b[1] * x / 2) ** (-2)),
    "Misra1c": lambda b, x: b[0] * (1 - (1 + 2 * b[1] * x) ** (-0.5)),
    "Misra1d": lambda b, x: b[0] * b[1] * x * ((1 + b[1] * x) ** (-1)),
    # Nelson models log[y]: the response below is log(y).
    "Nelson": lambda b, x: b[0] - b[1] * x[:, 0] * jnp.exp(-b[2] * x[:, 1]),
    "Rat42": lambda b, x: b[0] / (1 + jnp.exp(b[1] - b[2] * x)),
    "Rat43": lambda b, x: b[0] / ((1 + jnp.exp(b[1] - b[2] * x)) ** (1 / b[3])),
    "Roszman1": lambda b, x: b[0] - b[1] * x - jnp.arctan(b[2] / (x - b[3])) / jnp.pi,
    "Thurber": _cubic_cubic,
}
LOG_RESPONSE = {"Nelson"}

_RESIDUALS = {}


def residual_for(name):
    """One residual function object per formula, so that shared formulas compile once."""
    model = MODELS[name]
    if model not in _RESIDUALS:

        def residual(b, x, response):
            return model(b, x) - response

        _RESIDUALS[model] = residual
    return _RESIDUALS[model]


# -- the .dat format ---------------------------------------------------------------
@dataclass(frozen=True)
class Problem:
    name: str
    difficulty: str  # "lower" | "average" | "higher"
    names: tuple[str, ...]
    start1: np.ndarray
    start2: np.ndarray
    certified: np.ndarray
    certified_sd: np.ndarray
    certified_rss: float
    x: np.ndarray  # (N,) or (N, predictors)
    y: np.ndarray  # (N,)

    @property
    def response(self) -> np.ndarray:
        return np.log(self.y) if self.name in LOG_RESPONSE else self.y


def _number(pattern: str, text: str, path: Path) -> str:
    match = re.search(pattern, text)
    assert match, f"{path.name}: no match for {pattern!r}; is this a NIST StRD .dat file?"
    return match.group(1)


def parse(path: Path) -> Problem:
    """Read one NIST StRD nonlinear-regression .dat file."""
    lines = path.read_text().splitlines()
    text = "\n".join(lines)
    difficulty = _number(r"(Lower|Average|Higher) Level of Difficulty", text, path).lower()
    declared = int(_number(r"(\d+) Parameters", text, path))
    observations = int(_number(r"Number of Observations:\s*(\d+)", text, path))
    rows = [
        m.groups()
        for m in (
            re.match(r"\s*(b\d+)\s*=\s*(\S+)\s+(\S+)\s+(\S+)\s+(\S+)\s*$", line) for line in lines
        )
        if m
    ]
    assert len(rows) == declared, f"{path.name}: {len(rows)} parameter rows, {declared} declared"
    table = np.array([[float(v) for v in row[1:]] for row in rows])
    first, last = (
        int(v) for v in re.search(r"Data\s+\(lines\s+(\d+)\s+to\s+(\d+)\)", text).groups()
    )
    data = np.array([[float(v) for v in line.split()] for line in lines[first - 1 : last]])
    assert data.shape[0] == observations, f"{path.name}: {data.shape[0]} data rows"
    return Problem(
        name=path.stem,
        difficulty=difficulty,
        names=tuple(row[0] for row in rows),
        start1=table[:, 0],
        start2=table[:, 1],
        certified=table[:, 2],
        certified_sd=table[:, 3],
        certified_rss=float(_number(r"Residual Sum of Squares:\s*(\S+)", text, path)),
        x=data[:, 1] if data.shape[1] == 2 else data[:, 1:],
        y=data[:, 0],
    )


def lre(estimate, certified) -> np.ndarray:
    """Log relative error, capped at 15 digits (float64) for exact agreement."""
    estimate, certified = np.asarray(estimate, float), np.asarray(certified, float)
    with np.errstate(divide="ignore"):
        error = np.abs(estimate - certified) / np.abs(certified)
        return np.minimum(np.where(error > 0, -np.log10(error), 15.0), 15.0)


# -- one fit per problem, both starts in one call ------------------------------------
def _problems() -> dict[str, Problem]:
    if not NIST_DIR.is_dir():
        pytest.fail(
            f"NIST StRD data not found at {NIST_DIR}: the shared/nist_strd folder must sit "
            "next to the repository (../shared/nist_strd)",
            pytrace=False,
        )
    return {p.stem: parse(p) for p in sorted(NIST_DIR.glob("*.dat"))}


@pytest.fixture(scope="module")
def problems() -> dict[str, Problem]:
    return _problems()


def fit_problem(problem: Problem):
    """``minimize`` from both NIST starts (one vmapped call), default options."""
    parameters = Parameters(
        tuple(Parameter(n, float(v)) for n, v in zip(problem.names, problem.start1, strict=True))
    )
    return minimize(
        residual_for(problem.name),
        parameters,
        starts=np.stack([problem.start1, problem.start2]),
        args=(jnp.asarray(problem.x), jnp.asarray(problem.response)),
    )


@pytest.fixture(scope="module")
def fits(problems):
    return {name: fit_problem(problem) for name, problem in problems.items()}


NAMES = sorted(MODELS)


def test_all_27_problems_are_present_and_modelled(problems):
    assert len(problems) == 27, f"expected the 27 NIST problems in {NIST_DIR}"
    assert sorted(problems) == NAMES
    levels = {p.difficulty for p in problems.values()}
    assert levels == {"lower", "average", "higher"}


@pytest.mark.parametrize("name", NAMES)
def test_parameters_agree_with_certified_values_from_both_starts(name, problems, fits):
    problem, fit = problems[name], fits[name]
    # Acceptance: 6 digits on lower/average problems, 4 on higher, from each start.
    need = 4.0 if problem.difficulty == "higher" else 6.0
    for k in range(2):
        assert fit.runs.status[k] in CONVERGED, fit.runs.message(fit.runs.status[k])
        digits = lre(fit.runs.final[k], problem.certified).min()
        assert digits >= need, f"{name} start {k + 1}: {digits:.1f} digits"


@pytest.mark.parametrize("name", NAMES)
def test_standard_errors_agree_with_certified_standard_deviations(name, problems, fits):
    problem, fit = problems[name], fits[name]
    stderr = [fit.parameters[n].stderr for n in problem.names]
    # Acceptance: 3 digits on lower/average problems. Higher-difficulty problems carry
    # no digit requirement on standard deviations; they still must be finite and
    # agree to 2 digits, which a wrong covariance formula would not.
    need = 2.0 if problem.difficulty == "higher" else 3.0
    assert lre(stderr, problem.certified_sd).min() >= need


@pytest.mark.parametrize("name", NAMES)
def test_residual_sum_of_squares_matches_certified(name, problems, fits):
    problem, fit = problems[name], fits[name]
    # The certified RSS has 11 significant digits (rounding error <= 5e-11 relative).
    # On top of that, float64 evaluation of each residual carries an error of a few
    # ulps of the response, |d_i| <= 8 eps |y_i|, which shifts the computed RSS by at
    # most 2 ||r|| ||d|| + ||d||^2: this is what limits Lanczos1, whose certified
    # residuals (1e-13) are at the rounding level of its data.
    rounding = 8 * EPS * np.linalg.norm(problem.response)
    allowed = 1e-10 * problem.certified_rss + 2 * math.sqrt(fit.cost) * rounding + rounding**2
    for k in range(2):
        assert abs(fit.runs.cost[k] - problem.certified_rss) <= allowed


def test_lm_lmfit_and_scipy_agree_on_an_average_problem(problems):
    # Kirby2 (average difficulty, 5 parameters, well conditioned once scaled). All three
    # methods run to tight tolerances from start 1; at a non-degenerate minimum the
    # optimum is determined to about cond(J) * eps ~ 1e-10 relative, so 1e-7 leaves
    # room for the methods' different stopping rules.
    problem = problems["Kirby2"]
    parameters = Parameters(
        tuple(Parameter(n, float(v)) for n, v in zip(problem.names, problem.start1, strict=True))
    )
    args = (jnp.asarray(problem.x), jnp.asarray(problem.response))
    residual = residual_for("Kirby2")
    lm = minimize(residual, parameters, args=args)
    others = {m: minimize(residual, parameters, method=m, args=args) for m in ("lmfit", "scipy")}
    for method, other in others.items():
        assert other.success, f"{method}: {other.message}"
        assert other.method == method
        for name in problem.names:
            assert other.values[name] == pytest.approx(lm.values[name], rel=1e-7), method
            assert other.parameters[name].stderr == pytest.approx(
                lm.parameters[name].stderr, rel=1e-6
            )
        assert other.cost == pytest.approx(lm.cost, rel=1e-12)
    assert lre(lm.internal, problem.certified).min() >= 6
