"""A robot in a scene: distances and witness points against MuJoCo, gradients against finite differences.

MuJoCo (``mj_geomDistance``, its own collision code) is the independent
computation: the same primitives at the placements Pinocchio gives, in a
MuJoCo model (:mod:`powercube_snac.scenes.mujoco_twin`), must give the same
signed distances and witness points to 1e-6 m.
"""

from __future__ import annotations

import pickle
import threading

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.robots.collision import robot_geometry
from powercube_snac.robots.examples import example_robot
from powercube_snac.scenes import Box, Capsule, CollisionWorld, Plane, Scene, Sphere, collision_world
from powercube_snac.scenes.mujoco_twin import mujoco_distances

pytest.importorskip("mujoco")

# Obstacles in general position (a turned box, a tilted plane), so that witness points are unique.
OBSTACLES = [
    Sphere(center=(0.35, 0.15, 0.55), radius=0.06, name="ball"),
    Box(center=(0.3, -0.3, 0.4), size=(0.1, 0.2, 0.3), rpy=(0.1, 0.2, 0.3), name="crate"),
    Capsule(start=(-0.3, 0.3, 0.2), end=(-0.2, 0.4, 0.7), radius=0.04, name="pole"),
    Plane(point=(0.0, 0.0, -0.08), normal=(0.1, 0.05, 1.0), name="floor"),
]
SCENE = Scene(OBSTACLES, self_collision=True)
TOLERANCE = 1e-6  # [m]


@pytest.fixture(scope="module")
def world(robot: ps.Robot) -> CollisionWorld:
    return collision_world(robot, SCENE)


def configurations(robot: ps.Robot, n: int, seed: int) -> np.ndarray:
    return np.random.default_rng(seed).uniform(robot.lower, robot.upper, size=(n, robot.nq))


def test_the_pairs_are_moving_shapes_with_obstacles_and_the_self_pairs(world: CollisionWorld) -> None:
    geometry = world.geometry
    assert len(world.pairs) == len(geometry.self_pairs) + 11 * 4 == 86  # 11 moving PowerCube shapes
    assert {p.kind for p in world.pairs[:42]} == {"self"} and {p.kind for p in world.pairs[42:]} == {
        "obstacle"
    }
    assert not any(p.first == "base_link_0" for p in world.pairs if p.kind == "obstacle")


def world_kinds(world: CollisionWorld) -> list[tuple[str, str]]:
    shapes = world.model.geometryObjects
    return [
        (type(shapes[p.first].geometry).__name__, type(shapes[p.second].geometry).__name__)
        for p in world.model.collisionPairs
    ]


def test_distances_and_witness_points_equal_mujocos(robot: ps.Robot, world: CollisionWorld) -> None:
    compared, kinds = 0, set()
    for q in configurations(robot, 40, seed=1):
        found = world.distances(q)
        distance, fromto = mujoco_distances(world, q)
        assert np.abs(found.distance - distance).max() < TOLERANCE
        # Witness points of separated obstacle pairs: self pairs of parallel cube faces have no
        # unique ones, and in penetration both libraries' EPA bound the depth (checked above) but
        # leave the points of two curved shapes only to ~1e-5 m.
        kept = np.array([p.kind == "obstacle" for p in found.pairs]) & (found.distance > 0)
        assert np.abs(found.point_first[kept] - fromto[kept, :3]).max() < TOLERANCE
        assert np.abs(found.point_second[kept] - fromto[kept, 3:]).max() < TOLERANCE
        compared += int(kept.sum())
        kinds |= {k for k, keep in zip(world_kinds(world), kept) if keep}
    # Every obstacle kind against both PowerCube primitives (module boxes, tube cylinders).
    assert kinds == {(a, b) for a in ("Box", "Cylinder") for b in ("Sphere", "Box", "Capsule", "Halfspace")}
    assert compared > 1000


def test_the_normal_joins_the_witness_points(robot: ps.Robot, world: CollisionWorld) -> None:
    for q in configurations(robot, 10, seed=2):
        found = world.distances(q)
        along = np.einsum("pi,pi->p", found.normal, found.point_second - found.point_first)
        assert np.allclose(along, found.distance, atol=1e-9)
        assert np.allclose(np.linalg.norm(found.normal, axis=1), 1.0)
        assert found.minimum == pytest.approx(world.clearance(q), abs=0.0)
        assert found.pairs[found.closest] == world.pairs[int(np.argmin(found.distance))]


def test_the_gradient_equals_central_differences(robot: ps.Robot, world: CollisionWorld) -> None:
    # Distances converge to about 1e-11 m, so a central difference with h = 1e-6 rad is good to
    # ~1e-5 m/rad; pairs in penetration (EPA, 1e-7 m) and pairs whose nearest features switch
    # within +-h (the two step sizes disagree) are not differentiable this way and are skipped.
    h, checked, total = 1e-6, 0, 0
    for q in configurations(robot, 12, seed=3):
        found = world.distances(q, gradient=True)
        assert found.gradient is not None
        numeric = {}
        for step in (h, h / 2):
            numeric[step] = np.stack(
                [
                    (world.distances(q + step * e).distance - world.distances(q - step * e).distance)
                    / (2 * step)
                    for e in np.eye(robot.nq)
                ],
                axis=1,
            )
        smooth = (found.distance > 0) & (np.abs(numeric[h] - numeric[h / 2]).max(axis=1) < 1e-4)
        checked, total = checked + int(smooth.sum()), total + len(smooth)
        assert np.abs(found.gradient[smooth] - numeric[h][smooth]).max() < 1e-4
    assert checked >= 0.9 * total


def test_the_clearance_gradient_is_the_closest_pairs(robot: ps.Robot, world: CollisionWorld) -> None:
    q = configurations(robot, 1, seed=4)[0]
    found = world.distances(q, gradient=True)
    assert found.gradient is not None
    assert np.array_equal(world.clearance_gradient(q), found.gradient[found.closest])
    assert np.array_equal(SCENE.clearance_gradient(robot, q), found.gradient[found.closest])


def test_within_keeps_the_close_pairs_only(robot: ps.Robot, world: CollisionWorld) -> None:
    q = configurations(robot, 1, seed=5)[0]
    every = world.distances(q, gradient=True)
    close = world.distances(q, gradient=True, within=0.1)
    assert np.array_equal(close.index, np.flatnonzero(every.distance < 0.1))
    assert np.array_equal(close.distance, every.distance[close.index])
    assert close.gradient is not None and every.gradient is not None
    assert np.array_equal(close.gradient, every.gradient[close.index])
    assert close.pairs == tuple(world.pairs[k] for k in close.index)


def test_a_query_does_not_depend_on_the_ones_before(robot: ps.Robot) -> None:
    Q = configurations(robot, 30, seed=6)
    used = collision_world(robot, SCENE)
    for q in Q:
        used.distances(q)
    fresh = CollisionWorld(robot, SCENE)
    assert np.array_equal(used.distances(Q[0]).distance, fresh.distances(Q[0]).distance)


def test_threads_get_the_serial_answers(robot: ps.Robot, world: CollisionWorld) -> None:
    Q = configurations(robot, 40, seed=7)
    serial = [world.distances(q).distance for q in Q]
    results: dict[int, list[np.ndarray]] = {}

    def work(index: int) -> None:
        results[index] = [world.distances(q).distance for q in Q]

    threads = [threading.Thread(target=work, args=(i,)) for i in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    for answers in results.values():
        assert all(np.array_equal(a, b) for a, b in zip(answers, serial))


def test_worlds_pickle_and_are_cached(robot: ps.Robot, world: CollisionWorld) -> None:
    q = configurations(robot, 1, seed=8)[0]
    again = pickle.loads(pickle.dumps(world))
    assert again.pairs == world.pairs
    assert np.array_equal(again.distances(q).distance, world.distances(q).distance)
    assert SCENE.world(robot) is world


def test_the_plane_normal_need_not_be_a_unit_vector(robot: ps.Robot) -> None:
    q = configurations(robot, 1, seed=9)[0]
    unit = Scene([Plane(point=(0.0, 0.0, -0.1), normal=(0.0, 0.0, 1.0))])
    long = Scene([Plane(point=(0.0, 0.0, -0.1), normal=(0.0, 0.0, 5.0))])
    assert unit.clearance(robot, q) == pytest.approx(long.clearance(robot, q), abs=1e-12)


def test_capsules_are_never_farther_than_the_meshes_they_hold() -> None:
    panda = example_robot("panda")
    obstacles = [Sphere(center=(0.4, 0.2, 0.5), radius=0.05), Box(center=(0.3, -0.3, 0.3), size=(0.1,) * 3)]
    capsules = Scene(obstacles, self_collision=True).world(panda)
    meshes = Scene(obstacles, self_collision=True, meshes="mesh").world(panda)
    assert capsules.pairs == meshes.pairs
    for q in configurations(panda, 30, seed=10):
        mesh = meshes.distances(q).distance
        capsule = capsules.distances(q).distance
        outside = mesh > 0  # a mesh's distance is to its surface: unsigned inside
        assert np.all(capsule[outside] <= mesh[outside] + 1e-9)
    assert len(robot_geometry(panda).capsules) == 9


def test_a_depth_coals_epa_misses_is_found_at_a_looser_tolerance(robot: ps.Robot) -> None:
    # Found in the scene family (seed 23): coal's EPA reports -DBL_MAX for link 3's cylinder in the box.
    box = Box(
        center=(0.37109339355129534, -0.13562222674721763, 0.2856738875412512),
        size=(0.08486639134015797, 0.09632991310037026, 0.07582696831669353),
        rpy=(1.40308538368813, -1.7880256209730907, -1.0133168243228965),
        name="box",
    )
    q = np.array([-0.456794150473731, 1.649290851335165, -0.126075659375968, 0.968232660124664,
                  0.862414074228735, 1.999345596271543, -5.350661362894958])  # fmt: skip
    world = CollisionWorld(robot, Scene([box]))
    found = world.distances(q)
    k = [p.first for p in found.pairs].index("link3_1")
    assert -0.03 < found.distance[k] < 0.0  # about 17.5 mm deep, not -DBL_MAX
    assert -0.1 < world.clearance(q) == found.distance.min()
    gap = found.point_second[k] - found.point_first[k]
    assert abs(found.normal[k] @ gap - found.distance[k]) < 1e-4
    assert world.geometry_data.distanceRequests[int(found.index[k])].epa_tolerance == pytest.approx(1e-7)
