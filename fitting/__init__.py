"""Least-squares identification of seated-human models: engine, protocol, ranking.

>>> from seatfit.fitting import fit, rank
>>> result = fit("4dof", "synthetic_4dof", starts=64, seed=0)
>>> print(result)                # readable report; result.values in SI units
>>> ranking = rank("demo")       # the four model orders, ranked by AICc
>>> table = evaluate("iso5982_stht_mean", ["2dof", "4dof:wan_schimmels_1995"])  # no fit
"""

from seatfit.fitting._cohort import Cohort, cohort
from seatfit.fitting._evaluate import Evaluation, ParameterSet, evaluate, parameter_set
from seatfit.fitting._fit import fit
from seatfit.fitting._joint import joint_fit, separate_criteria
from seatfit.fitting._levenberg_marquardt import LMOptions
from seatfit.fitting._minimize import METHODS, Minimization, Runs, minimize
from seatfit.fitting._parameters import Parameter, Parameters
from seatfit.fitting._problem import Problem, build_problem
from seatfit.fitting._rank import rank
from seatfit.fitting._starts import sobol_starts
from seatfit.results import (
    Bootstrap,
    Curve,
    Direction,
    Estimate,
    FitResult,
    GoodnessOfFit,
    Identifiability,
    InformationCriteria,
    Multistart,
    Ranking,
    goodness_of_fit,
    information_criteria,
)

__all__ = [
    "METHODS",
    "Bootstrap",
    "Cohort",
    "Curve",
    "Direction",
    "Estimate",
    "Evaluation",
    "FitResult",
    "GoodnessOfFit",
    "Identifiability",
    "InformationCriteria",
    "LMOptions",
    "Minimization",
    "Multistart",
    "Parameter",
    "ParameterSet",
    "Parameters",
    "Problem",
    "Ranking",
    "Runs",
    "build_problem",
    "cohort",
    "evaluate",
    "fit",
    "goodness_of_fit",
    "information_criteria",
    "joint_fit",
    "minimize",
    "parameter_set",
    "rank",
    "separate_criteria",
    "sobol_starts",
]
