"""The clearance cost: its barrier, gradient and R, its registry entry, training and saving."""

from __future__ import annotations

import pickle
import warnings
from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.commands.compare import build_parser, chosen_costs
from powercube_snac.costs import COSTS, ClearanceCost, make_cost
from powercube_snac.experiments import default_experiments, paper_setup
from powercube_snac.scenes import Box, Scene, Sphere

# A ball beside the elbow of the configuration below, a box near the wrist.
Q0 = np.array([0.3, 0.5, -0.2, 1.0, 0.4, -0.6, 0.2])
SCENE = Scene(
    [Sphere(center=(0.33, 0.2, 0.66), radius=0.05), Box(center=(0.5, 0.25, 0.45), size=(0.1, 0.1, 0.1))],
    self_collision=True,
)
D_I = 0.1


@pytest.fixture(scope="module")
def cost(robot: ps.Robot) -> ClearanceCost:
    return make_cost(robot, "clearance", scene=SCENE, influence_distance=D_I)  # type: ignore[return-value]


def near(robot: ps.Robot, n: int, seed: int) -> np.ndarray:
    """Configurations around Q0 (inside the limits)."""
    rng = np.random.default_rng(seed)
    return np.clip(Q0 + rng.normal(scale=0.1, size=(n, robot.nq)), robot.lower + 0.01, robot.upper - 0.01)


def test_it_is_registered_and_needs_a_scene(robot: ps.Robot, cost: ClearanceCost) -> None:
    assert COSTS["clearance"] is ClearanceCost and cost.needs_scene and cost.bounded
    with pytest.raises(ps.InvalidInputError, match=r"make_cost\(robot, 'clearance', scene=Scene"):
        make_cost(robot, "clearance")
    # A run without a scene (compare's default costs) leaves it out; a --scene or an experiment
    # with scenes of its own adds it.
    args = build_parser().parse_args([])
    args.loaded_scene = None
    setup = paper_setup()
    names = [c.name for c in chosen_costs(args, robot, setup, default_experiments())]
    assert names == ["quadratic", "joint-limit"]
    with_scenes = [c.name for c in chosen_costs(args, robot, setup, ["scene-family"])]
    assert with_scenes == ["quadratic", "joint-limit", "clearance"]


def test_the_barrier_is_the_sum_over_close_pairs(robot: ps.Robot, cost: ClearanceCost) -> None:
    for q in near(robot, 10, seed=1):
        d = SCENE.distances(robot, q).distance
        assert np.all(d > 0)
        close = d[d < D_I]
        limits = ps.JointLimitCost(robot.lower, robot.upper).criterion(q)
        assert cost.criterion(q) == pytest.approx(np.sum((D_I / close - 1.0) ** 2) + limits, rel=1e-12)
    assert any(np.any(SCENE.distances(robot, q).distance < D_I) for q in near(robot, 10, seed=1))


def test_the_gradient_equals_central_differences(robot: ps.Robot, cost: ClearanceCost) -> None:
    # Distances are good to ~1e-11 m; H amplifies that by |dH/dd| = 2 (d_i/d - 1) d_i / d^2 per pair.
    h, checked = 1e-6, 0
    for q in near(robot, 16, seed=2):
        d = SCENE.distances(robot, q).distance
        if d.min() <= 1e-3:  # in contact (or touching within +-h): H is infinite
            continue
        close = d[d < D_I]
        noise = float(np.sum(2.0 * (D_I / close - 1.0) * D_I / close**2)) * 1e-11 / h
        numeric = np.array(
            [(cost.criterion(q + h * e) - cost.criterion(q - h * e)) / (2 * h) for e in np.eye(7)]
        )
        half = np.array(
            [(cost.criterion(q + h * e / 2) - cost.criterion(q - h * e / 2)) / h for e in np.eye(7)]
        )
        if np.abs(numeric - half).max() > 10 * (noise + 1e-6):  # a pair's nearest features switched
            continue
        assert np.abs(cost.gradient(q) - numeric).max() < 10 * (noise + 1e-6)
        checked += 1
    assert checked >= 10


def test_an_empty_scene_is_the_joint_limit_cost(robot: ps.Robot) -> None:
    empty = make_cost(robot, "clearance", scene=Scene())
    limits = ps.JointLimitCost(robot.lower, robot.upper)
    Q = robot.sample_configurations(20, *paper_setup().box, seed=0)
    assert np.array_equal(empty.criterion(Q), limits.criterion(Q))
    assert np.allclose(empty.gradient(Q), limits.gradient(Q), rtol=1e-14, atol=0.0)
    R, state = empty.input_weights(Q, empty.initial_state((20,)))
    R_limits, state_limits = limits.input_weights(Q, limits.initial_state((20,)))
    assert np.allclose(R, R_limits, rtol=1e-14) and np.allclose(state, state_limits, rtol=1e-14)


def test_the_rules_weigh_the_growing_joints(robot: ps.Robot) -> None:
    q0, q1 = near(robot, 2, seed=3)
    G0 = ClearanceCost(robot, SCENE, influence_distance=D_I, joint_limits=False).gradient(q0)
    G1 = ClearanceCost(robot, SCENE, influence_distance=D_I, joint_limits=False).gradient(q1)
    assert np.abs(G0).max() > 0
    always = ClearanceCost(robot, SCENE, influence_distance=D_I, joint_limits=False, rule="always")
    assert np.array_equal(always.input_weights(q0, None).R, 1.0 + np.abs(G0))
    previous = ClearanceCost(robot, SCENE, influence_distance=D_I, joint_limits=False)
    R, state = previous.input_weights(q0, previous.initial_state())
    assert np.array_equal(R, 1.0 + np.abs(G0))  # the first step penalises every joint
    R, _ = previous.input_weights(q1, state)
    assert np.array_equal(R, np.where(np.abs(G1) >= np.abs(G0), 1.0 + np.abs(G1), 1.0))
    direction = ClearanceCost(robot, SCENE, influence_distance=D_I, joint_limits=False, rule="direction")
    step = np.sign(np.arange(7) - 3.0)
    R = direction.step_weights(q0, None, step).R
    assert np.array_equal(R, np.where(step * G0 > 0, 1.0 + np.abs(G0), 1.0)) and direction.needs_direction


def test_contact_is_infinite_in_h_finite_in_r(robot: ps.Robot) -> None:
    touching = Scene([Sphere(center=(0.04, 0.02, 0.0), radius=0.02)])  # 35 mm deep in module 1
    cost = make_cost(robot, "clearance", scene=touching)
    q = np.zeros(robot.nq)
    assert cost.clearance(q) == pytest.approx(-0.035) and cost.criterion(q) == np.inf
    R = cost.input_weights(q, None).R
    assert np.all(np.isfinite(R)) and R.max() > 1e6
    e, dq = np.zeros((1, 3)), np.zeros((1, robot.nq))
    assert cost.trajectory_cost(q[None], e, dq) == np.inf


def test_batches_keep_their_shape(robot: ps.Robot, cost: ClearanceCost) -> None:
    Q = near(robot, 6, seed=4).reshape(2, 3, robot.nq)
    assert cost.criterion(Q).shape == (2, 3) and cost.gradient(Q).shape == (2, 3, 7)
    assert np.array_equal(cost.gradient(Q)[1, 2], cost.gradient(Q[1, 2]))
    assert cost.clearance(Q).shape == (2, 3)


def test_params_rebuild_the_cost_and_it_pickles(robot: ps.Robot, cost: ClearanceCost) -> None:
    params = cost.params()
    assert isinstance(params["scene"], str) and Scene.from_json(params["scene"]) == SCENE
    again = ClearanceCost.from_params(robot.nq, params)
    assert again.params() == params and again.robot.identity == robot.identity
    q = near(robot, 1, seed=5)[0]
    assert np.array_equal(again.gradient(q), cost.gradient(q))
    assert np.array_equal(pickle.loads(pickle.dumps(cost)).gradient(q), cost.gradient(q))
    with pytest.raises(ps.InvalidInputError, match="expected 6"):
        ClearanceCost.from_params(6, params)
    with pytest.raises(ps.InvalidInputError, match="lacks its 'robot' and 'scene'"):
        ClearanceCost.from_params(7, {k: v for k, v in params.items() if k != "robot"})


def test_a_panda_cost_rebuilds_with_its_meshes(panda: ps.Robot) -> None:
    cost = make_cost(panda, "clearance", scene=Scene(self_collision=True))
    again = ClearanceCost.from_params(panda.nq, cost.params())
    q = np.zeros(panda.nq)
    assert again.world.pairs == cost.world.pairs and again.clearance(q) == cost.clearance(q)


def test_the_optimum_is_refused_with_a_reason(cost: ClearanceCost) -> None:
    with pytest.raises(ps.InvalidInputError, match="second derivatives of the pair distances"):
        cost.smooth_weights(np.zeros((3, 7)), "pessimistic")


@pytest.mark.parametrize(
    ("params", "error", "message"),
    [
        ({"scene": "scene.json"}, ps.InvalidInputError, r"needs scene=Scene\(\.\.\.\)"),
        ({"scene": SCENE, "influence_distance": 0.0}, ps.InvalidInputError, "positive length"),
        ({"scene": SCENE, "influence_distance": np.nan}, ps.InvalidInputError, "positive length"),
        ({"scene": SCENE, "influence_distance": 10**400}, ps.InvalidInputError, "positive length"),
        ({"scene": SCENE, "influence_distance": "0.1"}, ps.InvalidInputError, "positive length"),
        ({"scene": SCENE, "rule": "sometimes"}, ps.UnknownNameError, "valid clearance rules"),
        ({"scene": SCENE, "lower": np.zeros(6), "upper": np.ones(6)}, ps.InvalidInputError, "6 joints"),
        ({"scene": SCENE, "upper": np.full(7, -3.0)}, ps.InvalidInputError, "lower < upper"),
    ],
)
def test_bad_parameters_are_refused(
    robot: ps.Robot, params: dict[str, object], error: type, message: str
) -> None:
    with pytest.raises(error, match=message):
        make_cost(robot, "clearance", **params)


def test_bad_configurations_are_refused(cost: ClearanceCost) -> None:
    with pytest.raises(ps.InvalidInputError, match=r"shape \(\.\.\., 7\)"):
        cost.criterion(np.zeros(6))
    with pytest.raises(ps.InvalidInputError, match="finite"):
        cost.gradient(np.full(7, np.inf))


TINY = {"targets": 100, "pool": 100, "held_out": 20, "targets_per_pass": 50, "progress": False}


def test_it_trains_saves_and_reloads(robot: ps.Robot, tmp_path: Path) -> None:
    cost = make_cost(robot, "clearance", scene=Scene([Sphere(center=(0.45, 0.1, 0.35), radius=0.06)]))
    # Whether the tiny critic's closed loop converges is not this test's question (see the README).
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.TrainingWarning)
        snac = ps.train(robot, cost, cube=paper_setup().box, seed=0, **TINY)
    assert snac.cost is cost
    loaded = ps.SNAC.load(snac.save(tmp_path / "clearance.npz"), robot)
    assert type(loaded.cost) is ClearanceCost and loaded.cost.params() == cost.params()
    q = robot.solve_position([0.45, 0.0, 0.15], np.full(robot.nq, 0.3))
    assert np.array_equal(loaded.step(q, [0.40, 0.05, 0.15]), snac.step(q, [0.40, 0.05, 0.15]))
