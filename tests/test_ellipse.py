"""The ellipse of eq. (18) and the per-instant iteration of Section VI-A."""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.controllers import make_controller
from powercube_snac.experiments import EllipsePath, ellipse, ellipse_start, iterate_instant, run_ellipse


def test_path_is_eq_18() -> None:
    path = EllipsePath()
    k = np.arange(126)
    points = path.point(k)
    np.testing.assert_allclose(points[:, 0], 0.45 + 0.15 * np.cos(0.05 * k))
    np.testing.assert_allclose(points[:, 1], 0.15 * np.sin(0.05 * k))
    np.testing.assert_allclose(points[:, 2], 0.15)
    assert path.instants_per_cycle == 126
    # One cycle of 126 instants closes the ellipse (126 * 0.05 rad ~ 2 pi).
    assert np.linalg.norm(path.point(126) - path.point(0)) < 0.15 * 0.05


def test_fitted_ellipse_of_the_paper_cube_is_the_paper_ellipse() -> None:
    fitted, paper_path = EllipsePath.fitted(ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER), EllipsePath()
    np.testing.assert_allclose(fitted.centre, paper_path.centre, atol=1e-15)
    np.testing.assert_allclose(fitted.radii, paper_path.radii, atol=1e-15)
    assert (fitted.rate, fitted.instants_per_cycle) == (paper_path.rate, paper_path.instants_per_cycle)


def test_powercube_start(robot: ps.Robot) -> None:
    q0 = ellipse_start(robot)
    np.testing.assert_allclose(robot.position(q0), EllipsePath().point(0), atol=1e-9)
    lower, upper = ps.joint_limit_bounds(robot)
    assert np.all((q0 > lower) & (q0 < upper))


def test_iteration_stops_below_epsilon(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    controller = make_controller("minimum-norm", robot, quadratic)
    q0 = ellipse_start(robot)
    times: list[float] = []
    target = EllipsePath().point(5)  # far enough to need several iterations
    theta, iterations, converged = iterate_instant(
        controller, q0, target, epsilon_max=0.01, max_iterations=50, times=times
    )
    assert converged and iterations >= 2 and len(times) == iterations
    assert np.linalg.norm(target - robot.position(theta)) < 0.01
    # At least one iteration even when the start already meets the tolerance.
    _, once, _ = iterate_instant(
        controller, q0, robot.position(q0), epsilon_max=0.01, max_iterations=50, times=[]
    )
    assert once == 1
    _, capped, ok = iterate_instant(controller, q0, target, epsilon_max=1e-12, max_iterations=3, times=[])
    assert capped == 3 and not ok


def test_run_records(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    controller = make_controller("damped-least-squares", robot, quadratic)
    trajectory, converged = run_ellipse(controller, quadratic, ellipse_start(robot))
    assert trajectory.q.shape == (127, 7) and trajectory.dq.shape == (126, 7)
    np.testing.assert_allclose(trajectory.q[1:], trajectory.q[:-1] + trajectory.dq, atol=1e-12)
    np.testing.assert_allclose(trajectory.x_d, EllipsePath().point(np.arange(127)))
    assert np.all(trajectory.iterations >= 1)
    # With an exact model the arm lands where the model predicted: below epsilon_max when converged.
    assert np.all(trajectory.error_norm[1:][converged] < 0.01)


@pytest.mark.parametrize("name", ["nullspace-gradient", "weighted-least-norm", "qp"])
def test_limit_aware_baselines_keep_theta4_inside(
    name: str, robot: ps.Robot, joint_limit: ps.JointLimitCost
) -> None:
    result = ellipse(make_controller(name, robot, joint_limit), joint_limit)
    assert result.metrics.limit_violations == 0
    assert result.metrics.joint_min_rad[3] > -1.25 and result.metrics.joint_max_rad[3] < 1.25
    assert result.metrics.success_rate == 1.0


def test_minimum_norm_leaves_the_theta4_bound(robot: ps.Robot, joint_limit: ps.JointLimitCost) -> None:
    result = ellipse(make_controller("minimum-norm", robot, joint_limit), joint_limit)
    assert result.metrics.joint_max_rad[3] > 1.25
    assert result.metrics.limit_violations > 0
    assert result.metrics.integral_cost is None


def test_bad_arguments(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    controller = make_controller("minimum-norm", robot, quadratic)
    with pytest.raises(ps.InvalidInputError, match="cycles"):
        run_ellipse(controller, quadratic, ellipse_start(robot), cycles=0)
    with pytest.raises(ps.InvalidInputError, match="shape"):
        ellipse(controller, quadratic, start=np.zeros(3))
