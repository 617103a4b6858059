"""Tracking a seeded family of paths: the family, the per-instant watch, the metrics."""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.comparison.report import experiment_table
from powercube_snac.comparison.run import run_comparison
from powercube_snac.controller import Controller
from powercube_snac.experiments import EXPERIMENTS, Settings
from powercube_snac.experiments.families import track_path, tracking_family
from powercube_snac.experiments.paths import KINDS, STEP_LENGTH, TrackedPath, path_family


def test_the_family_is_seeded_mixed_and_inside_the_box() -> None:
    family = path_family(9, seed=3)
    again = path_family(9, seed=3)
    other = path_family(9, seed=4)
    assert [p.kind for p in family] == list(KINDS) * 3
    for a, b in zip(family, again):
        np.testing.assert_array_equal(a.points, b.points)
    assert not np.array_equal(family[0].points, other[0].points)
    lower, upper = ps.paper.CUBE_LOWER + 0.02, ps.paper.CUBE_UPPER - 0.02
    for path in family:
        assert np.all(path.points >= lower - 1e-12) and np.all(path.points <= upper + 1e-12)
        assert 20 <= path.instants <= ps.paper.INSTANTS_PER_CYCLE
        # Constant arc length per instant, so a chord is at most one step (shorter on a bend).
        chords = np.linalg.norm(np.diff(path.points, axis=0), axis=1)
        assert chords.max() <= STEP_LENGTH + 1e-9 and np.median(chords) > 0.95 * STEP_LENGTH


def test_ellipses_of_the_family_are_planar_closed_curves() -> None:
    ellipse = path_family(1, seed=5)[0]
    assert ellipse.kind == "ellipse"
    centred = ellipse.points - ellipse.points.mean(axis=0)
    # Planar: the smallest singular value of the centred points vanishes.
    singular = np.linalg.svd(centred, compute_uv=False)
    assert singular[2] < 1e-9 * singular[0]


@pytest.mark.parametrize(
    ("kwargs", "fragment"),
    [({"count": 0}, "positive integers"), ({"step": 0.0}, "step positive"), ({"margin": 0.2}, "margin")],
)
def test_bad_family_settings_are_refused(kwargs: dict[str, float], fragment: str) -> None:
    with pytest.raises(ps.InvalidInputError, match=fragment):
        path_family(**kwargs)  # type: ignore[arg-type]


def test_an_unreachable_box_is_refused() -> None:
    with pytest.raises(ps.WorkspaceError, match="shrink or move it"):
        path_family(2, accept=lambda path: False)


def _straight(robot: ps.Robot) -> tuple[TrackedPath, np.ndarray]:
    q0 = ps.experiments.ellipse_start(robot)  # tip at the paper's ellipse's first point
    start = robot.position(q0)
    points = start + np.outer(np.arange(31) * STEP_LENGTH, [0.0, 1.0, 0.0])
    return TrackedPath("segment", points), q0


def test_a_converging_controller_never_grows_the_error(robot: ps.Robot, quadratic: ps.Cost) -> None:
    path, q0 = _straight(robot)
    run = track_path(ps.baselines.MinimumNorm(robot, gain=0.5), quadratic, path, q0)
    assert run.trajectory.iterations is not None and len(run.trajectory.iterations) == 30
    assert not run.grew.any() and run.converged.all()
    assert run.tracking_error_mm.max() < 10.0


class _Overshoot(Controller):
    """Minimum norm with a gain of 2.2: each iteration overshoots by 120 %, so the error grows."""

    name = "overshoot"

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        return 2.2 * np.linalg.lstsq(J, x_d - x, rcond=None)[0]


def test_an_overshooting_controller_is_caught_growing(robot: ps.Robot, quadratic: ps.Cost) -> None:
    path, q0 = _straight(robot)
    run = track_path(_Overshoot(robot), quadratic, path, q0, max_iterations=5)
    assert run.grew.any()
    assert not run.converged.all()


def test_family_metrics_pool_and_distribute(robot: ps.Robot, joint_limit: ps.JointLimitCost) -> None:
    controller = ps.baselines.WeightedLeastNorm(robot, lower=joint_limit.lower, upper=joint_limit.upper)
    result = tracking_family(controller, joint_limit, paths=3, seed=1)
    m = result.metrics
    assert result.experiment == "tracking" and m.paths == 3 and len(result.trajectories) == 3
    assert m.path_max_error_mm is not None and m.path_rms_error_mm is not None
    assert m.path_max_error_mm["min"] <= m.path_max_error_mm["median"] <= m.path_max_error_mm["max"]
    assert m.path_max_error_mm["max"] == pytest.approx(m.tracking_error_mm_max)
    assert m.paths_within_12mm is not None and 0.0 <= m.paths_within_12mm <= 1.0
    assert m.instants_error_grew == 0 and m.limit_violations == 0
    for trajectory in result.trajectories:
        # Every start respects the joint-limit bounds (theta_4 in (-1.25, 1.25)).
        assert np.all((trajectory.q[0] > joint_limit.lower) & (trajectory.q[0] < joint_limit.upper))


def test_compare_runs_the_tracking_experiment(robot: ps.Robot, joint_limit: ps.JointLimitCost) -> None:
    assert "tracking" in EXPERIMENTS
    comparison = run_comparison(
        robot,
        [joint_limit],
        critics=None,
        experiments=["tracking"],
        controllers=["weighted-least-norm", "nullspace-gradient"],
        settings=Settings(runs=2, optimal=False),
    )
    rows = comparison.to_json()["results"]
    assert [row["controller"] for row in rows] == ["weighted-least-norm", "nullspace-gradient"]
    assert rows[0]["metrics"]["paths"] == 2 and "path_max_error_mm" in rows[0]["metrics"]
    text = experiment_table(comparison, "tracking")
    assert "instants error grew" in text and "weighted-least-norm" in text


@pytest.fixture(scope="module")
def family_results(robot: ps.Robot) -> dict[str, ps.experiments.ExperimentResult]:
    """The 50-path family under the joint-limit cost, as ``compare --experiments tracking`` runs it."""
    from powercube_snac.controllers import make_controller

    cost = ps.JointLimitCost(*ps.joint_limit_bounds(robot))
    controllers = {
        "snac": ps.pretrained("joint-limit", robot),
        "snac-paper": ps.pretrained("joint-limit-paper", robot),
        "weighted-least-norm": make_controller("weighted-least-norm", robot, cost),
        "nullspace-gradient": make_controller("nullspace-gradient", robot, cost),
    }
    return {name: tracking_family(c, cost) for name, c in controllers.items()}


@pytest.mark.slow
def test_joint_limit_snac_tracks_the_family(family_results: dict) -> None:
    m = family_results["snac"].metrics
    assert m.paths == 50
    assert m.paths_within_12mm >= 0.95  # measured 49 of 50
    assert m.limit_violations == 0 and -1.25 < m.joint_min_rad[3] and m.joint_max_rad[3] < 1.25
    # Iterations per instant beside the classic joint-limit methods, with the same bounds.
    for name in ("weighted-least-norm", "nullspace-gradient"):
        peer = family_results[name].metrics
        assert peer.paths == 50 and peer.iterations_per_instant_mean >= 1.0
        assert peer.limit_violations == 0
    # Measured 2.69 before the descent fallback, 2.71 with it (WLN and NSG: 1.00): more than
    # the peers, whose pseudoinverse step lands on target at once. The bound 3.0 was set after
    # seeing 2.69, to catch a regression.
    assert m.iterations_per_instant_mean < 3.0


@pytest.mark.slow
def test_joint_limit_snac_error_never_grows_within_an_instant(family_results: dict) -> None:
    # Before the guard's descent fallback: 3 instants (0.3-0.75 mm at the 2nd iteration), each
    # a step whose e^T J dtheta <= 0. Now such steps go along R^-1 J^T e; measured 0 instants.
    snac = family_results["snac"].metrics
    assert snac.instants_error_grew == 0 and snac.paths_error_grew == 0


@pytest.mark.slow
def test_the_paper_faithful_snac_oscillates_off_the_paper_s_ellipse(family_results: dict) -> None:
    # Issue 13 as measured: 43 of 50 paths within 12 mm, the worst at 26 mm, 90 instants
    # whose predicted error grows while it iterates (the eq. 16 switch chattering). The bounds
    # were set after seeing those values, with margin: they pin the finding, not a goal.
    m = family_results["snac-paper"].metrics
    assert m.paths_within_12mm < 0.9
    assert m.instants_error_grew > 50
    assert m.tracking_error_mm_max > 20.0
    assert m.limit_violations == 0  # safe for theta_4, unsafe for the task
