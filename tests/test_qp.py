"""QP: bounds and speed limits hold, solvers by name, failures raise."""

from __future__ import annotations

import numpy as np
import pytest
import qpsolvers

import powercube_snac as ps
from powercube_snac.baselines import QP


def test_step_respects_joint_and_speed_bounds(robot: ps.Robot, rng: np.random.Generator) -> None:
    lower, upper = ps.joint_limit_bounds(robot)
    qp = QP(robot, lower=lower, upper=upper)
    for _ in range(20):
        q = rng.uniform(lower, upper)
        dq = qp.step(q, rng.uniform(ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER))
        assert np.all(q + dq <= upper - 1e-3 + 1e-6) and np.all(q + dq >= lower + 1e-3 - 1e-6)
        assert np.all(np.abs(dq) <= robot.velocity_limit * 0.2 + 1e-6)


def test_unconstrained_solution_is_regularised_least_squares(robot: ps.Robot) -> None:
    q = np.array([0.2, 0.5, 0.1, 0.9, 0.2, 0.6, 0.0])
    x, J = robot.kinematics(q)
    x_d = x + np.array([1e-3, -2e-3, 1e-3])
    expected = np.linalg.solve(J.T @ J + 1e-3 * np.eye(7), J.T @ (0.5 * (x_d - x)))
    np.testing.assert_allclose(QP(robot).step(q, x_d), expected, atol=1e-7)
    problem, scale = QP(robot).build_problem(q, x, J, x_d)
    assert scale == pytest.approx(0.5 * np.linalg.norm(x_d - x))
    assert problem.lb is not None and problem.ub is not None


@pytest.mark.parametrize("solver", sorted(qpsolvers.available_solvers))
def test_every_installed_solver_by_name(robot: ps.Robot, solver: str) -> None:
    q = np.array([0.2, 0.5, 0.1, 0.9, 0.2, 0.6, 0.0])
    dq = QP(robot, solver=solver).step(q, robot.position(q) + 0.002)
    assert np.all(np.isfinite(dq)) and np.linalg.norm(dq) > 0


def test_unknown_solver(robot: ps.Robot) -> None:
    with pytest.raises(ps.SolverNotFound, match="is not available; installed:") as info:
        QP(robot, solver="gurobi-nonexistent")
    assert "pip install" in str(info.value)


@pytest.mark.filterwarnings("ignore:OSQP exited with status")
def test_failed_solve_raises(robot: ps.Robot) -> None:
    qp = QP(robot, solver_options={"max_iter": 1, "eps_abs": 1e-12, "eps_rel": 1e-12, "raise_error": False})
    with pytest.raises(ps.SolverError, match="found no solution"):
        qp.step(np.zeros(7) + 0.3, [0.4, 0.1, 0.2])
