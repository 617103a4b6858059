"""The best local optimum found of a positioning run's integral cost, the reference for every controller.

Not certified global: the problem is non-convex (nonlinear kinematics), so the
reference is the best of several local solves; no controller run has beaten it.

The paper claims SNAC reaches the optimum of J_c = 1/2 sum(e^T Q e + dtheta^T R dtheta)
(eqs. 7, 17, 19). This subpackage computes that optimum over the whole sequence of
joint increments with the nonlinear kinematics, for the same start, target, horizon
and cost definition as a controller's run:

* :mod:`.problem`: the problem, its smooth models of R and their exact gradients;
* :mod:`.solver`: projected Gauss-Newton with banded solves;
* :mod:`.reference`: the best path over several starts (:func:`optimal_run`);
* :mod:`.rows`: the ``optimal`` row of a comparison and the controllers' cost ratios.
"""

from __future__ import annotations

from ..costs.joint_limit import PESSIMISTIC, RELAXED
from .problem import PositioningProblem, evaluate, positioning_problem, true_cost, value
from .reference import OptimalRun, optimal_run, riccati_rollout, zigzag
from .rows import NAME, TOLERANCE, add_optimal_reference, cost_ratios
from .solver import SolverResult, solve

__all__ = [
    "NAME",
    "PESSIMISTIC",
    "RELAXED",
    "TOLERANCE",
    "OptimalRun",
    "PositioningProblem",
    "SolverResult",
    "add_optimal_reference",
    "cost_ratios",
    "evaluate",
    "optimal_run",
    "positioning_problem",
    "riccati_rollout",
    "solve",
    "true_cost",
    "value",
    "zigzag",
]
