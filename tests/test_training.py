"""Training (Section V-C): real learning, seeds, reports, bad settings."""

from __future__ import annotations

import itertools
import warnings
from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.cli import warnings_as_lines
from powercube_snac.costs import make_cost
from powercube_snac.experiments import paper_setup
from powercube_snac.training import TrainingReport, train

SETUP = paper_setup()
SMALL = {
    "cube": SETUP.box,
    "targets": 3000,
    "pool": 3000,
    "held_out": 300,
    "targets_per_pass": 500,
    "progress": False,
}


@pytest.fixture(scope="module")
def trained(robot: ps.Robot) -> ps.SNAC:
    return train(robot, "quadratic", seed=4, **SMALL)


def test_training_is_real(trained: ps.SNAC) -> None:
    report = TrainingReport.from_json(trained.critic.info["training"])
    assert report.episodes == 3000 and report.steps > 3000
    assert report.residual_after < 0.8 * report.residual_before
    W = trained.critic.flat_weights
    assert np.ptp(W, axis=0).max() > 0.1  # zones learned different matrices
    assert report.passes and all(p["targets"] == 500 for p in report.passes)
    assert report.learning_rate == pytest.approx(0.2 / 0.5**2)


def test_same_seed_same_weights(robot: ps.Robot, trained: ps.SNAC) -> None:
    again = train(robot, "quadratic", seed=4, **SMALL)
    assert again.critic.weights.tobytes() == trained.critic.weights.tobytes()
    other = train(robot, "quadratic", seed=5, **SMALL)
    assert other.critic.weights.tobytes() != trained.critic.weights.tobytes()


def test_joint_limit_training_keeps_theta4_bound(robot: ps.Robot) -> None:
    snac = train(robot, SETUP.cost(robot, "joint-limit"), seed=0, **SMALL)
    assert snac.cost.name == "joint-limit"
    assert snac.cost.upper[3] == 1.25 and snac.critic.feedback_gain == 0.1
    assert snac.safeguard is not None


def test_training_safeguard_keeps_steps_inside_and_counts_the_others(robot: ps.Robot) -> None:
    cost = SETUP.cost(robot, "joint-limit")  # theta_4 in (-1.25, 1.25)
    free = TrainingReport.from_json(train(robot, cost, seed=0, **SMALL).critic.info["training"])
    guarded = train(robot, cost, seed=0, safeguard=True, linearisation="mid-range", **SMALL)
    report = TrainingReport.from_json(guarded.critic.info["training"])
    assert report.config.safeguard and report.config.linearisation == "mid-range"
    assert report.outside_bounds == 0.0  # every step clipped inside, 1 mrad from the bounds
    assert free.outside_bounds > 0.0  # without it some steps leave theta_4's (-1.25, 1.25)
    assert free.config.safeguard is False  # the position task's default: the paper's rule
    # The mid-range linearisation point keeps the Riccati start's R small (the nearest one: R_5 ~ 450).
    theta = np.asarray(guarded.critic.info["theta_f0"])
    assert np.max(guarded.cost.input_weights(theta, guarded.cost.initial_state()).R) < 50.0


def test_progress_callback(robot: ps.Robot) -> None:
    calls: list[tuple[int, int]] = []
    train(
        robot,
        "quadratic",
        seed=0,
        targets=300,
        pool=300,
        held_out=50,
        progress=False,
        callback=lambda done, total: calls.append((done, total)),
    )
    assert calls[-1] == (300, 300)
    assert all(a[0] <= b[0] for a, b in itertools.pairwise(calls))


@pytest.mark.filterwarnings("ignore::RuntimeWarning")  # the overflow this test provokes
def test_divergence_is_reported(robot: ps.Robot) -> None:
    with pytest.raises(ps.TrainingDivergedError, match="lower the learning rate"):
        train(
            robot, "quadratic", seed=0, targets=2000, pool=500, held_out=50, progress=False, learning_rate=1e6
        )


@pytest.mark.parametrize(
    ("kwargs", "error", "message"),
    [
        ({"targets": 0}, ps.InvalidInputError, "targets must be a positive integer"),
        ({"targets": -5}, ps.InvalidInputError, "targets must be a positive integer"),
        ({"grid": 1}, ps.InvalidInputError, "grid"),
        ({"learning_rate": -1.0}, ps.InvalidInputError, "learning_rate"),
        ({"linearisation": "far"}, ps.InvalidInputError, "linearisation must be one of nearest, mid-range"),
        ({"safeguard": "yes"}, ps.InvalidInputError, "safeguard must be True, False or None"),
        ({"cube": ([3.0, 3.0, 3.0], [3.1, 3.1, 3.1])}, ps.WorkspaceError, "reachable workspace"),
        ({"cube": ([0.0, 0.0, 0.0], [0.0, 1.0, 1.0])}, ps.InvalidInputError, "lower < upper"),
    ],
)
def test_bad_settings(robot: ps.Robot, kwargs: dict[str, object], error: type, message: str) -> None:
    settings = {"targets": 100, "progress": False, "pool": 100, **kwargs}
    with pytest.raises(error, match=message):
        train(robot, "quadratic", **settings)  # type: ignore[arg-type]


def test_unknown_cost(robot: ps.Robot) -> None:
    with pytest.raises(ps.UnknownNameError, match="valid costs: clearance, joint-limit, quadratic"):
        make_cost(robot, "minimum-time")


def test_not_redundant() -> None:
    from powercube_snac.robots.powercube import POWERCUBE_DH
    from powercube_snac.robots.urdf import dh_urdf, urdf_string

    three = ps.Robot.from_urdf_string(urdf_string(dh_urdf(POWERCUBE_DH[:3], name="three")), tip="tip")
    with pytest.raises(ps.NotRedundantError, match="3 joints; a 3-D position task needs at least 4"):
        train(three, "quadratic", targets=10, progress=False)


def test_commands_print_a_training_warning_as_one_line(capsys: pytest.CaptureFixture[str]) -> None:
    with warnings_as_lines():
        warnings.warn("the critic\n   ran away", ps.TrainingWarning, stacklevel=1)
    assert capsys.readouterr().err == "warning: the critic ran away\n"
    with pytest.warns(RuntimeWarning, match="other"), warnings_as_lines():
        warnings.warn("other", RuntimeWarning, stacklevel=1)


def test_a_numpy_bool_safeguard_is_saved_as_a_bool(robot: ps.Robot, tmp_path: Path) -> None:
    snac = train(robot, "quadratic", targets=200, pool=200, held_out=20, progress=False, safeguard=np.True_)
    assert snac.critic.info["training"]["config"]["safeguard"] is True
    snac.save(tmp_path / "critic.npz")  # the report is JSON
