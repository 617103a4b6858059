"""Pose tuning: the pose rows get their own choices, grids grow past an edge, and the files are per arm."""

from __future__ import annotations

import json
import math

import pytest

import powercube_snac as ps
from powercube_snac.comparison.tuning import (
    DOMAIN_MAX,
    MAX_EXTENSIONS,
    TUNED_ON,
    Choice,
    Score,
    _extended,
    document,
    entry_task,
    grid,
    grids,
    load_tuned,
    packaged_file,
    read_tuned_file,
    tune,
)
from powercube_snac.controllers import controller_class
from powercube_snac.experiments import Settings, paper_setup
from powercube_snac.robots.examples import example_robot

#: The arms with committed pose choices.
POSE_TUNED_ARMS = ("powercube", "panda", "xarm7")


def check_committed_choice(c: dict, task: str) -> None:
    """A committed choice: from its grid searched (the declared one and what edges added), on an
    edge only where the domain ends or the extensions ran out, never worse than the paper's setting."""
    searched = c["grid"]
    assert c["candidates"] == math.prod(len(values) for values in searched.values())
    for name, values in grids(task)[c["controller"]].items():
        assert set(values) <= set(searched[name])
        value = c["params"][name]
        assert value in searched[name]
        on_edge = value in (min(searched[name]), max(searched[name]))
        assert (name in c["edges"]) == on_edge
        if on_edge:
            at_domain_end = value == DOMAIN_MAX.get(name)
            capped = len(searched[name]) - len(values) >= MAX_EXTENSIONS
            assert at_domain_end or capped, (c["controller"], name, value)
    paper, best = c["paper_score"], c["score"]
    assert best["infinite_runs"] <= paper["infinite_runs"]
    if best["infinite_runs"] == paper["infinite_runs"] and paper["mean_cost"] is not None:
        assert best["mean_cost"] <= paper["mean_cost"]


def _arm(name: str) -> ps.Robot:
    return ps.powercube() if name == "powercube" else example_robot(name)


def test_an_edge_grows_geometrically_until_the_domain_or_the_cap() -> None:
    values = {"gain": [0.5, 1.0], "damping": [0.01, 0.1]}
    added: dict[str, int] = {}
    # The gain sits at its domain's end (K <= 1): not extended; the damping grows by x10.
    assert _extended(values, {"gain": 1.0, "damping": 0.1}, added)
    assert values == {"gain": [0.5, 1.0], "damping": [0.01, 0.1, 1.0]}
    assert _extended(values, {"gain": 0.5, "damping": 0.01}, added)
    assert values == {"gain": [0.25, 0.5, 1.0], "damping": [0.001, 0.01, 0.1, 1.0]}
    assert not _extended(values, {"gain": 0.5, "damping": 0.01}, added)  # inside: nothing grows
    for _ in range(2 * MAX_EXTENSIONS):
        _extended(values, {"gain": values["gain"][0], "damping": values["damping"][-1]}, added)
    assert added == {"damping up": MAX_EXTENSIONS, "gain down": MAX_EXTENSIONS, "damping down": 1}
    assert max(values["gain"]) == DOMAIN_MAX["gain"]


def test_a_pose_choice_is_recorded_under_the_pose_row(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    settings = Settings.of(paper_setup(), seed=1000, runs=2, steps=20, optimal=False)
    choice = tune(
        robot,
        quadratic,
        "damped-least-squares",
        "random-targets",
        settings=settings,
        task="pose",
        extend=True,
    )
    assert (choice.experiment, choice.task) == ("pose-random-targets", "pose")
    declared = grids("pose")["damped-least-squares"]
    assert choice.searched is not None
    for name, values in declared.items():
        assert set(values) <= set(choice.searched[name])
        assert choice.params[name] in choice.searched[name]
    # Every point of the grid searched was scored (the paper's setting is one of them).
    assert choice.candidates == math.prod(len(values) for values in choice.searched.values())
    assert controller_class("damped-least-squares").paper_params in grid("damped-least-squares", "pose")
    # A parameter still on an edge is named, and only then.
    for name, values in choice.searched.items():
        on_edge = choice.params[name] in (values[0], values[-1])
        assert (name in choice.edges) == on_edge


def test_load_tuned_maps_pose_rows_apart_from_position_rows(robot: ps.Robot, tmp_path) -> None:
    pose = Choice(
        "pose-random-targets",
        "quadratic",
        "pink",
        {"gain": 0.9, "posture_cost": 1e-3},
        Score(0, 1.0),
        Score(0, 2.0),
        3,
        task="pose",
    )
    position = Choice(
        "random-targets",
        "quadratic",
        "qp",
        {"gain": 0.6, "regularization": 0.1},
        Score(0, 1.0),
        Score(0, 2.0),
        3,
    )
    path = tmp_path / "tuned.json"
    path.write_text(json.dumps(document(robot, [pose], kept=[position.to_json()])))
    table = load_tuned(robot, path)
    assert table == {
        ("pose-random-targets", "quadratic", "pink"): {"gain": 0.9, "posture_cost": 1e-3},
        ("random-targets", "quadratic", "qp"): {"gain": 0.6, "regularization": 0.1},
    }
    assert read_tuned_file(path)["tasks"] == ["pose", "position"]


def test_an_arm_without_a_packaged_file_gets_no_tuned_rows() -> None:
    assert not packaged_file(example_robot("z1")).exists()
    assert load_tuned(example_robot("z1")) == {}


@pytest.mark.parametrize("arm", POSE_TUNED_ARMS)
def test_each_pose_tuned_arm_has_every_pose_choice(arm: str) -> None:
    robot = _arm(arm)
    data = read_tuned_file(packaged_file(robot))
    assert data["identity"] == robot.identity and data["seed"] == 1000
    pose = [c for c in data["choices"] if entry_task(c) == "pose"]
    tuned = [n for n in grids("pose") if controller_class(n).available()]
    rows = {f"pose-{TUNED_ON[e]}" for e in ("fixed-target", "random-targets")}
    assert {(c["experiment"], c["cost"], c["controller"]) for c in pose} == {
        (e, c, n) for e in rows for c in ("quadratic", "joint-limit") for n in tuned
    }
    for c in pose:
        check_committed_choice(c, "pose")
    # Every pose row of compare gets a tuned row for each tuned controller.
    table = load_tuned(robot)
    for row in ("pose-fixed-target", "pose-random-targets"):
        for n in tuned:
            assert (row, "quadratic", n) in table and (row, "joint-limit", n) in table


def test_retuning_a_pose_choice_finds_the_committed_one(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    data = read_tuned_file(packaged_file(robot))
    stored = next(
        c
        for c in data["choices"]
        if (c["experiment"], c["cost"], c["controller"]) == ("pose-fixed-target", "quadratic", "minimum-norm")
    )
    choice = tune(robot, quadratic, "minimum-norm", "fixed-target", task="pose", extend=True)
    assert choice.params == stored["params"] and choice.candidates == stored["candidates"]
    assert choice.score.to_json()["mean_cost"] == pytest.approx(stored["score"]["mean_cost"], rel=1e-9)
