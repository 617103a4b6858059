"""The ellipse from seeded starts: chosen without a controller, inside the bounds, summarised by start."""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.controllers import make_controller
from powercube_snac.experiments import EllipsePath, ellipse_from_starts
from powercube_snac.experiments.paths import ellipse_starts


def test_starts_are_on_the_ellipse_inside_the_bounds(robot: ps.Robot, joint_limit: ps.JointLimitCost) -> None:
    lower, upper = joint_limit.lower, joint_limit.upper
    starts = ellipse_starts(robot, lower, upper, count=6, seed=3, clearance=0.05)
    assert starts.shape == (6, 7)
    np.testing.assert_allclose(robot.positions(starts), np.tile(EllipsePath().point(0), (6, 1)), atol=1e-9)
    margin = 0.05 * (upper - lower)
    assert np.all(starts > lower + margin) and np.all(starts < upper - margin)
    # Seeded: the same seed gives the same starts, another seed others; and they differ from each other.
    np.testing.assert_array_equal(starts, ellipse_starts(robot, lower, upper, count=6, seed=3))
    assert not np.allclose(starts, ellipse_starts(robot, lower, upper, count=6, seed=4))
    assert np.min(np.ptp(starts, axis=0)[:6]) > 0.1


def test_metrics_give_median_and_worst_over_starts(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    controller = make_controller("minimum-norm", robot, quadratic)
    result = ellipse_from_starts(controller, quadratic, starts=3, seed=1)
    m = result.metrics
    assert result.experiment == "ellipse-starts" and len(result.trajectories) == 3
    per_start = [float(np.max(t.error_norm[1:])) * 1e3 for t in result.trajectories]
    assert m.tracking_error_mm_max_worst == pytest.approx(max(per_start))
    assert m.tracking_error_mm_max_median == pytest.approx(float(np.median(per_start)))
    # The SPEC field: the worst instant of any start.
    assert m.tracking_error_mm_max == pytest.approx(max(per_start))
    costs = [t.cost for t in result.trajectories]
    assert m.integral_cost_median == pytest.approx(float(np.median(costs)))
    assert m.integral_cost_worst == pytest.approx(max(costs))
    assert m.iterations_per_instant_median is not None and m.iterations_per_instant_worst is not None
    assert m.iterations_per_instant_median <= m.iterations_per_instant_worst
    assert m.starts_with_violations is not None and 0 <= m.starts_with_violations <= 3


def test_bad_requests_say_what_to_change(robot: ps.Robot) -> None:
    with pytest.raises(ps.InvalidInputError, match="count must be a positive integer, got 0"):
        ellipse_starts(robot, robot.lower, robot.upper, count=0)
    with pytest.raises(ps.InvalidInputError, match=r"clearance is a share of the joint range in \[0, 0.5\)"):
        ellipse_starts(robot, robot.lower, robot.upper, clearance=0.6)
    far = EllipsePath(centre=(3.0, 0.0, 0.0))
    with pytest.raises(ps.WorkspaceError, match=r"only 0 of 20 random seeds .* ask for fewer"):
        ellipse_starts(robot, robot.lower, robot.upper, far, count=2, attempts=10)
