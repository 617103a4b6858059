"""Controllers in a scene, the experiments with scenes of their own, and ``compare --scene``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.commands import compare
from powercube_snac.commands.compare import main as compare_main
from powercube_snac.comparison import run_comparison
from powercube_snac.controllers import CONTROLLERS, SNAC, controller_class, make_controller
from powercube_snac.critic_rpc import RpcCritic
from powercube_snac.experiments import Settings, paper_setup
from powercube_snac.experiments.clearance import clearances
from powercube_snac.experiments.obstacles import elbow_ball
from powercube_snac.experiments.paths import ellipse_start
from powercube_snac.experiments.positioning import START_CLEARANCE, run_positioning
from powercube_snac.experiments.scene_family import scene_family, unobstructed_path
from powercube_snac.scenes import Scene, Sphere

Q0 = np.array([0.3, 0.5, -0.2, 1.0, 0.4, -0.6, 0.2])
BALL = Scene([Sphere(center=(0.33, 0.2, 0.66), radius=0.05, name="ball")])
SETUP = paper_setup()
#: The baselines that keep clear of a scene (the peers are tested apart: optional libraries).
AWARE = [n for n, cls in CONTROLLERS.items() if cls.keeps_clearance and not cls.peer]


def snac_for(robot: ps.Robot) -> ps.controllers.CriticSource:
    """The shipped critic of each cost's scene-free part, R from the cost itself."""
    return lambda cost: SNAC(robot, ps.pretrained(cost.scene_free().name, robot).critic, cost)


def through_ball_target(robot: ps.Robot) -> np.ndarray:
    """A tip target whose straight joint path from Q0 runs the elbow through the ball."""
    world = BALL.world(robot)
    g = world.clearance_gradient(Q0)
    return robot.position(Q0 - 0.3 * g / np.linalg.norm(g))


@pytest.mark.parametrize("name", [*AWARE, "snac"])
def test_the_clearance_aware_controllers_stay_clear_where_the_plain_one_collides(
    robot: ps.Robot, name: str
) -> None:
    cost = SETUP.cost(robot, "clearance", scene=BALL)
    target = through_ball_target(robot)
    plain = run_positioning(make_controller("minimum-norm", robot, cost), cost, Q0, target, steps=40)
    assert clearances(robot, BALL, plain.q).min() < 0.0
    aware = make_controller(name, robot, cost, critics=snac_for(robot))
    run = run_positioning(aware, cost, Q0, target, steps=40)
    assert clearances(robot, BALL, run.q).min() > 0.0


def test_only_a_cost_with_a_scene_makes_a_controller_keep_clear(robot: ps.Robot) -> None:
    with_scene = SETUP.cost(robot, "clearance", scene=BALL)
    scene_free = SETUP.cost(robot, "joint-limit")
    for name in AWARE:
        assert controller_class(name).keeps_clearance
        assert make_controller(name, robot, with_scene).clearance_safeguard is not None
        assert getattr(make_controller(name, robot, scene_free), "clearance_safeguard", None) is None
    snac = snac_for(robot)
    assert snac(with_scene).clearance_safeguard is not None and snac(scene_free).clearance_safeguard is None


def test_compare_runs_a_cost_with_a_scene_on_an_rpc_critic_fitted_once(
    robot: ps.Robot, monkeypatch: pytest.MonkeyPatch
) -> None:
    fits: list[str] = []
    fit = compare.train

    def counted(*args: object, **kwargs: object) -> SNAC:
        fits.append(str(kwargs.get("critic")))
        return fit(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(compare, "train", counted)
    args = compare.build_parser().parse_args(["--experiments", "scene-family"])
    args.controllers = compare.chosen_controllers(args)
    factory, setup = compare.snac_factory(robot, args)
    scene_free = factory(setup.cost(robot, "joint-limit"))
    first, second = (factory(setup.cost(robot, "clearance", scene=s)) for s in (BALL, Scene()))
    assert scene_free.critic.trainable and scene_free.cost.scene is None  # the shipped zone critic
    assert isinstance(first.critic, RpcCritic) and first.cost.scene == BALL
    assert first.critic.cost["name"] == second.critic.cost["name"] == "joint-limit"
    assert first.critic.coefficients.tobytes() == second.critic.coefficients.tobytes()
    assert fits == ["rpc"]  # fitted once for every scene


def test_a_scene_and_a_cost_with_one_are_not_both_taken(robot: ps.Robot) -> None:
    cost = SETUP.cost(robot, "clearance", scene=BALL)
    for name in AWARE:
        with pytest.raises(ps.InvalidInputError, match="not both"):
            controller_class(name)(robot, scene=BALL, clearance=cost)


def test_the_ellipse_ball_sits_on_the_elbows_path(robot: ps.Robot) -> None:
    s = Settings.of(SETUP)
    points = s.ellipse.point(np.arange(s.ellipse.instants_per_cycle + 1))
    start = ellipse_start(robot, s.ellipse)
    case = elbow_ball(robot, points, start, SETUP.scene_bounds, s.box)
    reference = unobstructed_path(robot, points, start)
    assert reference is not None
    along = clearances(robot, case.scene, reference)
    assert along[0] >= START_CLEARANCE and along.min() < 0.0


def test_the_scene_family_is_seeded_and_cuts_each_unobstructed_path(robot: ps.Robot) -> None:
    cases = scene_family(robot, count=2, seed=11, bounds=SETUP.scene_bounds)
    again = scene_family(robot, count=2, seed=11, bounds=SETUP.scene_bounds)
    assert [c.scene for c in cases] == [c.scene for c in again] and len(cases) == 2
    for case in cases:
        reference = unobstructed_path(robot, case.points, case.start)
        assert reference is not None
        along = clearances(robot, case.scene, reference)
        assert along[0] >= START_CLEARANCE and along.min() < 0.0


@pytest.mark.slow
def test_on_the_family_the_aware_rows_never_collide_and_the_plain_row_does(robot: ps.Robot) -> None:
    costs = [SETUP.cost(robot, "clearance", scene=Scene())]
    settings = Settings.of(SETUP, optimal=False, scene_count=3, seed=11)
    comparison = run_comparison(
        robot,
        costs,
        critics=snac_for(robot),
        experiments=["scene-family"],
        controllers=["minimum-norm", *AWARE, "snac"],
        settings=settings,
    )
    rows = {r.controller: r.metrics for r in comparison.results if r.settings == "paper"}
    assert rows["minimum-norm"].collision_runs >= 1
    for name in [*AWARE, "snac"]:
        assert rows[name].collision_runs == 0 and rows[name].scenes == 3


def test_compare_with_a_scene_file_reports_collisions(robot: ps.Robot, tmp_path: Path) -> None:
    scene_file = tmp_path / "ball.json"
    BALL.save(scene_file)
    out = tmp_path / "rows.json"
    common = ["--no-optimal", "--no-tuned", "--no-progress", "--runs", "2", "--steps", "15"]
    common += ["--experiments", "fixed-target", "--controllers", "minimum-norm", "qp"]
    assert compare_main([*common, "--scene", str(scene_file), "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["results"]
    assert {r["cost"] for r in rows} == {"quadratic", "joint-limit", "clearance"}
    assert all(r["metrics"]["collision_runs"] is not None for r in rows)
    assert compare_main([*common, "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["results"]
    assert {r["cost"] for r in rows} == {"quadratic", "joint-limit"}
    assert all(r["metrics"]["collision_runs"] is None for r in rows)


def test_minks_geoms_give_the_worlds_distances(robot: ps.Robot) -> None:
    mujoco = pytest.importorskip("mujoco")
    pytest.importorskip("mink")
    mink = make_controller("mink", robot, SETUP.cost(robot, "clearance", scene=BALL))
    world = BALL.world(robot)
    data = mujoco.MjData(mink.mj_model)
    for q in [Q0, *robot.sample_configurations(5, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=2)]:
        data.qpos[:] = q
        mujoco.mj_forward(mink.mj_model, data)
        ours = world.distances(q).distance
        theirs = [
            mujoco.mj_geomDistance(mink.mj_model, data, mink._geom(p.first), mink._geom(p.second), 10.0, None)
            for p in world.model.collisionPairs
        ]
        assert np.allclose(theirs, ours, atol=1e-6, rtol=0.0)


@pytest.mark.parametrize("name", ["pink", "mink"])
def test_the_peers_stay_clear_where_the_plain_one_collides(robot: ps.Robot, name: str) -> None:
    cost = SETUP.cost(robot, "clearance", scene=BALL)
    try:
        peer = make_controller(name, robot, cost)
    except ps.PeerDependencyError:
        pytest.skip(f"{name} is not installed")
    run = run_positioning(peer, cost, Q0, through_ball_target(robot), steps=40)
    assert clearances(robot, BALL, run.q).min() > 0.0
