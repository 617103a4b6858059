"""Distance queries per configuration: the PowerCube among three obstacles, with and without self pairs.

Each query runs Pinocchio's forward kinematics (with the joint Jacobians for
the gradient), places the shapes and asks coal for every pair; the bare
FK + Jacobian call is timed in the same run as the yardstick. The Panda rows
time its capsules against its meshes and record, in ``extra_info``, how far
the capsules' distances fall below the meshes' over seeded configurations.

Run: ``pytest benchmarks/test_clearance.py --benchmark-only``.
"""

from __future__ import annotations

import itertools
import warnings

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.costs import make_cost
from powercube_snac.experiments import paper_setup
from powercube_snac.robots.examples import example_robot
from powercube_snac.scenes import Box, Capsule, Scene, Sphere

pytestmark = pytest.mark.benchmark(group="clearance", warmup=True, max_time=1.0, min_rounds=200)

OBSTACLES = (
    Sphere(center=(0.45, 0.1, 0.35), radius=0.06),
    Box(center=(0.3, -0.3, 0.4), size=(0.1, 0.2, 0.3), rpy=(0.1, 0.2, 0.3)),
    Capsule(start=(-0.3, 0.3, 0.2), end=(-0.2, 0.4, 0.7), radius=0.04),
)
SCENES = {"obstacles": Scene(OBSTACLES), "obstacles+self": Scene(OBSTACLES, self_collision=True)}


def configurations(robot: ps.Robot, n: int = 500, seed: int = 0) -> itertools.cycle[np.ndarray]:
    return itertools.cycle(list(np.random.default_rng(seed).uniform(robot.lower, robot.upper, (n, robot.nq))))


def label(benchmark: object, method: str, way: str, pairs: int) -> None:
    benchmark.extra_info.update({"method": method, "way": way, "pairs": pairs})  # type: ignore[attr-defined]


def test_kinematics_reference(benchmark, robot) -> None:
    cycle = configurations(robot)
    label(benchmark, "pinocchio-fk-jacobian", "reference", 0)
    benchmark(lambda: robot.kinematics(next(cycle), check=False))


@pytest.mark.parametrize("scene", list(SCENES))
def test_clearance(benchmark, robot, scene: str) -> None:
    world, cycle = SCENES[scene].world(robot), configurations(robot)
    label(benchmark, f"powercube-{scene}", "clearance", len(world.pairs))
    assert np.isfinite(benchmark(lambda: world.clearance(next(cycle))))


@pytest.mark.parametrize("scene", list(SCENES))
def test_distances_and_gradients(benchmark, robot, scene: str) -> None:
    world, cycle = SCENES[scene].world(robot), configurations(robot)
    label(benchmark, f"powercube-{scene}", "distances+gradient", len(world.pairs))
    found = benchmark(lambda: world.distances(next(cycle), gradient=True, check=False))
    assert found.gradient is not None and found.gradient.shape == (len(world.pairs), robot.nq)


@pytest.mark.parametrize("scene", list(SCENES))
def test_clearance_cost_weights(benchmark, robot, scene: str) -> None:
    cost, cycle = make_cost(robot, "clearance", scene=SCENES[scene]), configurations(robot)
    label(benchmark, f"powercube-{scene}", "clearance-cost-R", len(cost.world.pairs))
    R = benchmark(lambda: cost.input_weights(next(cycle), None).R)
    assert R.shape == (robot.nq,)


@pytest.fixture(scope="module")
def panda() -> ps.Robot:
    return example_robot("panda")


def capsule_shortfall(panda: ps.Robot, n: int = 200) -> tuple[float, float]:
    """Largest and median (mesh - capsule) distance [m] over the pairs outside the meshes, n seeded q."""
    capsules = Scene(OBSTACLES, self_collision=True).world(panda)
    meshes = Scene(OBSTACLES, self_collision=True, meshes="mesh").world(panda)
    gaps = []
    for q in np.random.default_rng(1).uniform(panda.lower, panda.upper, (n, panda.nq)):
        mesh, capsule = meshes.distances(q).distance, capsules.distances(q).distance
        outside = mesh > 0
        gaps.append(mesh[outside] - capsule[outside])
    every = np.concatenate(gaps)
    return float(every.max()), float(np.median(every))


@pytest.mark.parametrize("meshes", ["capsule", "mesh"])
def test_panda_clearance(benchmark, panda, meshes: str) -> None:
    world, cycle = Scene(OBSTACLES, self_collision=True, meshes=meshes).world(panda), configurations(panda)
    label(benchmark, f"panda-{meshes}", "clearance", len(world.pairs))
    if meshes == "capsule":
        largest, median = capsule_shortfall(panda)
        benchmark.extra_info.update(capsule_shortfall_max_m=largest, capsule_shortfall_median_m=median)
    benchmark(lambda: world.clearance(next(cycle)))


TRAINING = {"targets": 300, "pool": 300, "held_out": 50, "targets_per_pass": 100, "progress": False}


@pytest.mark.benchmark(group="clearance-training")
@pytest.mark.parametrize("cost_name", ["joint-limit", "clearance"])
def test_training_time(benchmark, robot, cost_name: str) -> None:
    """One tiny training run (300 targets) per cost: the joint-limit cost against the clearance cost."""
    scene = SCENES["obstacles+self"]
    params = {"scene": scene} if cost_name == "clearance" else {}
    cost = make_cost(robot, cost_name, **params)
    label(benchmark, f"train-{cost_name}", "training", len(scene.world(robot).pairs) if params else 0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ps.TrainingWarning)
        benchmark.pedantic(
            lambda: ps.train(robot, cost, cube=paper_setup().box, seed=0, **TRAINING), rounds=1, iterations=1
        )
