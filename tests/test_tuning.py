"""Tuned baselines: the search is documented, disjoint from the reported seeds, and reproducible."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.comparison.tuning import (
    TUNED_ON,
    TUNING_SEED,
    entry_task,
    grid,
    grids,
    load_tuned,
    packaged_file,
    tune,
)
from powercube_snac.controllers import controller_class, make_controller
from powercube_snac.experiments import Settings, fixed_target
from powercube_snac.robots.examples import example_robot
from test_tuning_pose import check_committed_choice


@pytest.fixture(scope="module")
def committed() -> dict:
    return json.loads(packaged_file().read_text())


def _choice(committed: dict, experiment: str, cost: str, controller: str) -> dict:
    return next(
        c
        for c in committed["choices"]
        if (c["experiment"], c["cost"], c["controller"]) == (experiment, cost, controller)
    )


@pytest.mark.parametrize(
    ("experiment", "cost_name", "controller"),
    [("fixed-target", "quadratic", "minimum-norm"), ("random-targets", "joint-limit", "weighted-least-norm")],
)
def test_retuning_finds_the_committed_choice(
    committed: dict,
    experiment: str,
    cost_name: str,
    controller: str,
    robot: ps.Robot,
    quadratic: ps.QuadraticCost,
    joint_limit: ps.JointLimitCost,
) -> None:
    cost = quadratic if cost_name == "quadratic" else joint_limit
    choice = tune(robot, cost, controller, experiment)
    stored = _choice(committed, experiment, cost_name, controller)
    assert choice.params == stored["params"]
    assert choice.score.infinite_runs == stored["score"]["infinite_runs"]
    assert choice.score.to_json()["mean_cost"] == pytest.approx(stored["score"]["mean_cost"], rel=1e-9)


def test_the_file_covers_every_baseline_experiment_and_cost(committed: dict, robot: ps.Robot) -> None:
    assert committed["identity"] == robot.identity and committed["seed"] == TUNING_SEED
    position = [c for c in committed["choices"] if entry_task(c) == "position"]
    keys = {(c["experiment"], c["cost"], c["controller"]) for c in position}
    assert keys == {
        (e, c, n) for e in set(TUNED_ON.values()) for c in ("quadratic", "joint-limit") for n in grids()
    }
    for c in position:
        # Chosen from the grid searched, and never worse than the paper's setting on the tuning set.
        check_committed_choice(c, "position")


def test_the_grid_holds_the_paper_setting() -> None:
    # Otherwise "tuned" could be worse than "paper" on the tuning set.
    for name in grids():
        assert controller_class(name).paper_params in grid(name)


def test_tuning_starts_are_not_the_reported_ones(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    reported = Settings()
    assert TUNING_SEED != reported.seed
    controller = make_controller("minimum-norm", robot, quadratic)
    a = fixed_target(controller, quadratic, starts=10, steps=1, seed=reported.seed)
    b = fixed_target(controller, quadratic, starts=10, steps=1, seed=TUNING_SEED)
    starts_a = np.array([t.q[0] for t in a.trajectories])
    starts_b = np.array([t.q[0] for t in b.trajectories])
    assert np.min(np.linalg.norm(starts_a[:, None] - starts_b[None], axis=2)) > 1e-3


def test_load_tuned_maps_the_ellipse_and_skips_other_robots(robot: ps.Robot) -> None:
    table = load_tuned(robot)
    assert table["ellipse", "quadratic", "qp"] == table["ellipse-starts", "quadratic", "qp"]
    # The PowerCube's file is not the Panda's; the Panda's own file holds both tasks' rows.
    panda = example_robot("panda")
    assert load_tuned(panda, packaged_file()) == {}
    rows = {row for row, _, _ in load_tuned(panda)}
    assert {"random-targets", "pose-random-targets", "ellipse"} <= rows


def test_bad_tuned_file_says_how_to_make_one(robot: ps.Robot, tmp_path: Path) -> None:
    path = tmp_path / "bad.json"
    path.write_text("{}")
    with pytest.raises(ps.InvalidInputError, match=r"is not a tuned-parameters file .* --out FILE"):
        load_tuned(robot, path)


def test_unknown_gain_is_refused(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    message = r"minimum-norm has no gain\(s\) \['k0'\]; it takes \['gain'\]"
    with pytest.raises(ps.InvalidInputError, match=message):
        make_controller("minimum-norm", robot, quadratic, params={"k0": 0.1})
    with pytest.raises(ps.UnknownNameError, match="tuned baseline"):
        grid("snac")
