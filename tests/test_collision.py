"""The robot's collision shapes come from its URDF, reduced as its kinematics; self pairs follow the rules."""

from __future__ import annotations

import pickle

import coal
import numpy as np
import pinocchio as pin
import pytest

import powercube_snac as ps
from powercube_snac.robots.collision import CONTACT_SAMPLES, MESH_MODES, RobotGeometry, robot_geometry
from powercube_snac.robots.examples import EXAMPLE_SRDFS, example_robot
from powercube_snac.scenes import Scene


def test_the_powercube_shapes_are_its_urdf_cubes_and_tubes(robot: ps.Robot) -> None:
    geometry = robot_geometry(robot)
    kinds = [type(o.geometry).__name__ for o in geometry.model.geometryObjects]
    assert kinds == ["Box"] + ["Box", "Cylinder", "Box"] * 2 + ["Box", "Cylinder", "Box", "Box", "Cylinder"]
    assert geometry.names[0] == "base_link_0" and geometry.joints.tolist() == [
        0, 1, 1, 2, 3, 3, 4, 5, 5, 6, 7, 7,
    ]  # fmt: skip
    module1 = geometry.model.geometryObjects[1].geometry
    assert np.allclose(module1.halfSide, 0.055)  # the 110 mm base module
    assert geometry.capsules == {}  # primitives stay as they are


def test_self_pairs_leave_out_one_body_its_neighbours_and_permanent_contacts(robot: ps.Robot) -> None:
    geometry = robot_geometry(robot)
    parents = list(robot.model.parents)
    for i, j in geometry.self_pairs:
        a, b = geometry.joints[i], geometry.joints[j]
        assert a != b and parents[a] != b and parents[b] != a
    # The PowerCube's zero-length DH links put tube i inside module i + 2: in contact at any q.
    assert set(geometry.excluded["permanent contact"]) == {
        ("link1_1", "link3_0"), ("link1_1", "link3_1"), ("link3_1", "link5_0"),
        ("link3_1", "link5_1"), ("link5_1", "link7_0"), ("link5_1", "link7_1"),
    }  # fmt: skip
    assert geometry.excluded["srdf"] == []
    names = geometry.names
    every = {
        (names[i], names[j])
        for i in range(len(names))
        for j in range(i + 1, len(names))
        if geometry.joints[i] != geometry.joints[j]
    }
    kept = {(names[i], names[j]) for i, j in geometry.self_pairs}
    assert kept | {p for pairs in geometry.excluded.values() for p in pairs} == every
    assert len(kept) == 42


def test_excluded_contacts_touch_at_new_random_configurations(robot: ps.Robot) -> None:
    geometry = robot_geometry(robot)
    model = geometry.model.copy()
    model.removeAllCollisionPairs()
    index = {name: k for k, name in enumerate(geometry.names)}
    for a, b in geometry.excluded["permanent contact"]:
        model.addCollisionPair(pin.CollisionPair(index[a], index[b]))
    data = pin.GeometryData(model)
    rng = np.random.default_rng(99)  # other draws than the selection's
    for q in rng.uniform(robot.lower, robot.upper, size=(CONTACT_SAMPLES, robot.nq)):
        pin.computeDistances(robot.model, robot.data, model, data, q)
        assert all(r.min_distance < 0.0 for r in data.distanceResults)


def test_the_panda_srdf_pairs_are_left_out(panda: ps.Robot) -> None:
    geometry = robot_geometry(panda)
    disabled = set(geometry.excluded["srdf"])
    assert ("panda_link0_0", "panda_link2_0") in disabled  # "Never" in panda.srdf
    assert len(geometry.self_pairs) == 44
    kept = {(geometry.names[i], geometry.names[j]) for i, j in geometry.self_pairs}
    assert not kept & disabled
    # The fingers ride on joint 7 after the reduction, as in the kinematic model.
    fingers = [k for k, n in enumerate(geometry.names) if "finger" in n]
    assert fingers and set(geometry.joints[fingers]) == {panda.model.getJointId("panda_joint7")}


def test_every_mesh_vertex_is_inside_its_capsule(panda: ps.Robot) -> None:
    exact = robot_geometry(panda, "mesh")
    capsules = robot_geometry(panda, "capsule")
    meshes = [o for o in exact.model.geometryObjects if o.geometry.getObjectType() == coal.OBJECT_TYPE.OT_BVH]
    assert len(meshes) == len(capsules.capsules) == 9
    for mesh in meshes:
        fit = capsules.capsules[mesh.name]
        vertices = np.asarray(mesh.geometry.vertices())
        assert fit.contains(vertices, tolerance=1e-9).all()
        shape = capsules.model.geometryObjects[capsules.model.getGeometryId(mesh.name)]
        assert isinstance(shape.geometry, coal.Capsule)
        assert shape.geometry.radius == pytest.approx(fit.radius)
        assert 2.0 * shape.geometry.halfLength == pytest.approx(fit.length)


@pytest.mark.parametrize("mode", MESH_MODES)
def test_each_mesh_mode_gives_its_shapes(panda: ps.Robot, mode: str) -> None:
    geometry = robot_geometry(panda, mode)
    link4 = geometry.model.geometryObjects[geometry.model.getGeometryId("panda_link4_0")].geometry
    expected = {"capsule": coal.Capsule, "convex": coal.ConvexBase, "mesh": coal.BVHModelBase}[mode]
    assert isinstance(link4, expected)
    assert geometry.self_distances(np.zeros(panda.nq)).shape == (len(geometry.self_pairs),)


def test_robot_geometry_is_cached_and_pickles(robot: ps.Robot) -> None:
    assert robot_geometry(robot) is robot_geometry(robot, "capsule") is Scene().world(robot).geometry
    again = pickle.loads(pickle.dumps(robot_geometry(robot)))
    assert again.names == robot_geometry(robot).names and again.self_pairs == robot_geometry(robot).self_pairs


def test_srdfs_of_the_example_arms_exist() -> None:
    for name in EXAMPLE_SRDFS:
        assert example_robot(name).source.srdf  # type: ignore[union-attr]


def test_a_robot_without_a_urdf_has_no_shapes(robot: ps.Robot) -> None:
    bare = ps.Robot(robot.model, robot.tip, name="bare")
    with pytest.raises(ps.CollisionModelError, match=r"load it with Robot\.from_urdf"):
        RobotGeometry(bare)


def test_a_missing_mesh_is_reported() -> None:
    xml = ps.powercube_urdf().replace('<box size="0.11 0.11 0.11"/>', '<mesh filename="package://no/a.stl"/>')
    robot = ps.Robot.from_urdf_string(xml, "tip")
    with pytest.raises(ps.CollisionModelError, match="package_dirs"):
        RobotGeometry(robot)


def test_a_malformed_srdf_is_reported(robot: ps.Robot) -> None:
    robot = ps.Robot.from_urdf_string(ps.powercube_urdf(), "tip", srdf="<robot><disable_collisions")
    with pytest.raises(ps.CollisionModelError, match="fix the SRDF"):
        RobotGeometry(robot)


def test_an_unknown_mesh_mode_is_refused(robot: ps.Robot) -> None:
    with pytest.raises(ps.UnknownNameError, match="capsule, convex, mesh"):
        RobotGeometry(robot, "spheres")
