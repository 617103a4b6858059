"""A robot's collision geometry: Pinocchio's ``GeometryModel`` from its own URDF, and its self pairs.

The shapes are the URDF's ``<collision>`` elements, read by
``pin.buildGeomFromUrdfString`` from the text the robot was loaded from
(:attr:`Robot.source`, meshes found in its ``package_dirs``) and reduced with
``pin.buildReducedModel`` exactly as the kinematics were: a link behind a
locked joint (a finger, a head) rides on the chain joint before it.
Distances come from coal, Pinocchio's own collision library.

Meshes (:data:`MESH_MODES`):

* ``"capsule"`` (the default): each mesh is replaced by a capsule holding all
  its vertices (:func:`~powercube_snac.robots.capsules.fit_capsule`), an
  approximation on the safe side with smooth distances;
* ``"convex"``: the convex hull of each mesh (signed distances, exact for a
  convex mesh, gradients that jump between faces);
* ``"mesh"``: the triangles themselves, exact but piecewise, and not signed: a
  shape wholly inside a mesh is at a positive distance from its surface.

Primitives (boxes, cylinders, spheres, capsules such as the PowerCube's
modules and tubes) are kept as they are.

Self-collision pairs join shapes on different bodies (joints), leaving out:

* shapes on one body (rigidly joined: their distance never changes);
* a body and its parent or child (they touch at their joint by construction);
* the ``disable_collisions`` of the robot's SRDF, if it has one;
* pairs in contact in every one of :data:`CONTACT_SAMPLES` seeded random
  configurations within the limits: permanent contact by construction (the
  PowerCube's zero-length DH links put the tube of link i inside the module of
  link i + 2), which no motion can clear, so it carries no information.
"""

from __future__ import annotations

import functools
import warnings
from typing import TYPE_CHECKING

import coal
import numpy as np
import pinocchio as pin

from ..exceptions import CollisionModelError, UnknownNameError
from .capsules import CapsuleFit, fit_capsule
from .chain import chain_reduction

if TYPE_CHECKING:
    from .robot import Robot

#: How meshes are turned into collision shapes (see the module docstring).
MESH_MODES = ("capsule", "convex", "mesh")
#: Seeded random configurations that decide which self pairs are in permanent contact.
CONTACT_SAMPLES = 100
#: GJK tolerance [m] of every distance query (coal's default is 1e-6): separated pairs'
#: distances agree with MuJoCo's to about 1e-11 m, witness points on curved sides to 1e-6 m.
GJK_TOLERANCE = 1e-12
#: EPA tolerance [m] (penetration depths). Tighter than about 1e-8, coal 3's EPA returned a
#: wrong depth (three times too deep) for a cylinder deep in a capsule, so it stays at 1e-7.
EPA_TOLERANCE = 1e-7

#: Robot geometries kept by :func:`robot_geometry` (least recently used dropped first).
CACHED_GEOMETRIES = 16


class RobotGeometry:
    """The collision shapes of a robot on its reduced model, and its self-collision pairs.

    Build it once per robot with :func:`robot_geometry` (cached). The geometry
    model is shared read-only; the distance workspace (``pin.GeometryData``)
    is the caller's.

    Attributes:
        robot: The robot.
        meshes: How meshes were turned into shapes, one of :data:`MESH_MODES`.
        model: The ``pin.GeometryModel`` (its ``collisionPairs`` are the self pairs).
        names: Shape names, in model order.
        joints: The joint (body) index each shape rides on; 0 is the fixed base.
        capsules: The fitted capsule of each mesh replaced by one, in its mesh's frame.
        self_pairs: ``(i, j)`` shape indices of the self-collision pairs.
        excluded: Why the other pairs between bodies were left out:
            ``{"adjacent" | "srdf" | "permanent contact": [(name, name), ...]}``.
    """

    def __init__(self, robot: Robot, meshes: str = "capsule") -> None:
        """Read the shapes from the robot's URDF and choose the self pairs.

        Args:
            robot: A robot loaded from a URDF (``Robot.from_urdf``, ``powercube()``,
                ``example_robot(...)``).
            meshes: One of :data:`MESH_MODES`.

        Raises:
            UnknownNameError: ``meshes`` is not a mode.
            CollisionModelError: The robot has no URDF behind it, a mesh cannot
                be found or read, or the SRDF is malformed.
        """
        if meshes not in MESH_MODES:
            raise UnknownNameError("mesh mode", str(meshes), MESH_MODES)
        self.robot, self.meshes = robot, meshes
        self.model, self.capsules = _shapes(robot, meshes)
        self.names = tuple(str(o.name) for o in self.model.geometryObjects)
        self.joints = np.array([o.parentJoint for o in self.model.geometryObjects], dtype=int)
        self.self_pairs, self.excluded = _self_pairs(self)
        self.model.removeAllCollisionPairs()
        for i, j in self.self_pairs:
            self.model.addCollisionPair(pin.CollisionPair(i, j))

    def __getstate__(self) -> dict[str, object]:
        """Pickle as the robot and the mode (the shapes are rebuilt from the URDF)."""
        return {"robot": self.robot, "meshes": self.meshes}

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__init__(state["robot"], state["meshes"])  # type: ignore[misc]

    @property
    def moving(self) -> np.ndarray:
        """Indices of the shapes a joint moves (not on the fixed base)."""
        return np.flatnonzero(self.joints > 0)

    def self_distances(self, q: np.ndarray, geometry_data: pin.GeometryData | None = None) -> np.ndarray:
        """Signed distances [m] of :attr:`self_pairs` at configuration ``q`` [rad] (checked)."""
        q = self.robot.check_configuration(q)
        data = geometry_data if geometry_data is not None else new_geometry_data(self.model)
        pin.computeDistances(self.robot.model, self.robot.data, self.model, data, q)
        return np.array([result.min_distance for result in data.distanceResults])


def robot_geometry(robot: Robot, meshes: str = "capsule") -> RobotGeometry:
    """The :class:`RobotGeometry` of ``robot``, built on first use and cached.

    The cache keeps the last :data:`CACHED_GEOMETRIES` (robot, mode) pairs
    (and so their robots) alive.
    """
    return _cached_geometry(robot, meshes)


@functools.lru_cache(maxsize=CACHED_GEOMETRIES)
def _cached_geometry(robot: Robot, meshes: str) -> RobotGeometry:
    return RobotGeometry(robot, meshes)


def new_geometry_data(model: pin.GeometryModel) -> pin.GeometryData:
    """A distance workspace for ``model``: tolerances :data:`GJK_TOLERANCE`, :data:`EPA_TOLERANCE`.

    GJK is not warm-started from the previous query (coal's default is to):
    a deep penetration's depth then depended on the configuration queried
    before, so a rerun could give other numbers.
    """
    data = pin.GeometryData(model)
    for request in data.distanceRequests:
        request.gjk_tolerance = GJK_TOLERANCE
        request.epa_tolerance = EPA_TOLERANCE
        request.gjk_max_iterations = 1000
        request.gjk_initial_guess = coal.GJKInitialGuess.DefaultGuess
        with warnings.catch_warnings():  # deprecated, but still what turns the cached guess off
            warnings.simplefilter("ignore", DeprecationWarning)
            request.enable_cached_gjk_guess = False
    return data


def _shapes(robot: Robot, meshes: str) -> tuple[pin.GeometryModel, dict[str, CapsuleFit]]:
    """The reduced geometry model of ``robot``'s URDF, meshes turned into shapes by ``meshes``."""
    source = robot.source
    if source is None:
        raise CollisionModelError(
            f"robot {robot.name!r} was built from a Pinocchio model, so there is no URDF to read its "
            "collision shapes from; load it with Robot.from_urdf or Robot.from_urdf_string"
        )
    try:
        full = pin.buildModelFromXML(source.urdf)
        shapes = pin.buildGeomFromUrdfString(
            full, source.urdf, pin.GeometryType.COLLISION, package_dirs=list(source.package_dirs)
        )
    except Exception as exc:  # Pinocchio raises bare ValueError/RuntimeError
        raise CollisionModelError(
            f"cannot read the collision shapes of {robot.name!r} ({exc}); for meshes under "
            "package://, pass the folder holding the package (Robot.from_urdf_string(package_dirs=...))"
        ) from exc
    to_lock, reference = chain_reduction(full, source.tip, dict(source.locked))
    reduced = full
    if to_lock:
        reduced, shapes = pin.buildReducedModel(full, shapes, to_lock, reference)
    if list(reduced.names) != list(robot.model.names) or reduced.nframes != robot.model.nframes:
        raise CollisionModelError(f"the URDF recorded for {robot.name!r} does not give the robot's chain")
    model = pin.GeometryModel()
    capsules: dict[str, CapsuleFit] = {}
    for shape in shapes.geometryObjects:
        model.addGeometryObject(_converted(shape, meshes, capsules))
    return model, capsules


def _converted(shape: pin.GeometryObject, meshes: str, capsules: dict[str, CapsuleFit]) -> pin.GeometryObject:
    """``shape`` itself, or a copy whose mesh became a capsule or convex hull (``meshes``)."""
    geometry = shape.geometry
    if geometry.getObjectType() != coal.OBJECT_TYPE.OT_BVH or meshes == "mesh":
        return shape
    out = shape.copy()
    if meshes == "convex":
        geometry.buildConvexRepresentation(False)
        out.geometry = geometry.convex
        return out
    fit = fit_capsule(np.asarray(geometry.vertices()))
    capsules[str(shape.name)] = fit
    axis = fit.end - fit.start
    rotation = z_axis_to(axis / fit.length) if fit.length > 0.0 else np.eye(3)
    centre = 0.5 * (fit.start + fit.end)
    out.geometry = coal.Capsule(fit.radius, fit.length)
    out.placement = shape.placement * pin.SE3(rotation, centre)
    return out


def z_axis_to(direction: np.ndarray) -> np.ndarray:
    """A rotation taking the z axis onto the unit vector ``direction``."""
    quaternion = pin.Quaternion.FromTwoVectors(np.array([0.0, 0.0, 1.0]), np.asarray(direction, float))
    return np.asarray(quaternion.matrix())


def _self_pairs(
    geometry: RobotGeometry,
) -> tuple[tuple[tuple[int, int], ...], dict[str, list[tuple[str, str]]]]:
    """The self pairs of ``geometry`` and the pairs left out, by reason (see the module docstring)."""
    robot, model, joints, names = geometry.robot, geometry.model, geometry.joints, geometry.names
    parents = list(robot.model.parents)
    excluded: dict[str, list[tuple[str, str]]] = {"adjacent": [], "srdf": [], "permanent contact": []}
    candidates = []
    for i in range(len(names)):
        for j in range(i + 1, len(names)):
            a, b = int(joints[i]), int(joints[j])
            if a == b:
                continue
            if parents[a] == b or parents[b] == a:
                excluded["adjacent"].append((names[i], names[j]))
            else:
                candidates.append((i, j))
    model.removeAllCollisionPairs()
    for i, j in candidates:
        model.addCollisionPair(pin.CollisionPair(i, j))
    if robot.source is not None and robot.source.srdf is not None:
        try:
            pin.removeCollisionPairsFromXML(robot.model, model, robot.source.srdf, False)
        except Exception as exc:
            raise CollisionModelError(
                f"cannot apply the SRDF of {robot.name!r} ({exc}); fix the SRDF"
            ) from exc
        kept = {(p.first, p.second) for p in model.collisionPairs}
        excluded["srdf"] = [(names[i], names[j]) for i, j in candidates if (i, j) not in kept]
        candidates = [pair for pair in candidates if pair in kept]
    contact = _permanent_contacts(geometry, model)
    excluded["permanent contact"] = [
        (names[i], names[j]) for k, (i, j) in enumerate(candidates) if contact[k]
    ]
    return tuple(pair for k, pair in enumerate(candidates) if not contact[k]), excluded


def _permanent_contacts(geometry: RobotGeometry, model: pin.GeometryModel) -> np.ndarray:
    """Per collision pair of ``model``: in contact at every seeded random configuration."""
    robot = geometry.robot
    if not len(model.collisionPairs):
        return np.zeros(0, dtype=bool)
    rng = np.random.default_rng(0)
    data = new_geometry_data(model)
    contact = np.ones(len(model.collisionPairs), dtype=bool)
    for q in rng.uniform(robot.lower, robot.upper, size=(CONTACT_SAMPLES, robot.nq)):
        pin.computeDistances(robot.model, robot.data, model, data, q)
        contact &= np.array([result.min_distance <= 0.0 for result in data.distanceResults])
    return contact
