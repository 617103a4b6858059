"""The arm's shapes from its URDF, and where Pinocchio puts them at every step."""

from __future__ import annotations

import base64
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from ..exceptions import UnknownNameError, URDFError
from ..robots.robot import Robot

#: Mesh formats the viewer's loaders read, and how their bytes go into the page.
MESH_FORMATS = {".dae": "text", ".obj": "text", ".stl": "base64"}
#: URDF geometry kinds a page can show.
GEOMETRY_KINDS = {"visual": pin.GeometryType.VISUAL, "collision": pin.GeometryType.COLLISION}


@dataclass(frozen=True)
class ArmGeometry:
    """The shapes of a robot and the models that place them.

    Attributes:
        model: Pinocchio model with the robot's joints (the others locked as the robot has them).
        geometry: The shapes, each fixed to a joint of ``model``.
        shapes: One JSON description per shape (``box``, ``cylinder``, ``sphere`` or ``mesh``;
            ``fixed`` if no joint moves it), ``{}`` for a shape the page cannot draw.
        skipped: Names of URDF shapes the page cannot draw (unknown mesh format, other kinds).
    """

    model: pin.Model
    geometry: pin.GeometryModel
    shapes: tuple[dict[str, Any], ...]
    skipped: tuple[str, ...]

    def poses(self, configurations: np.ndarray) -> np.ndarray:
        """World poses of every shape at every configuration, ``(steps, shapes, 7)``.

        Each pose is (x, y, z [m], qx, qy, qz, qw), from ``pin.updateGeometryPlacements``.
        """
        data, geometry_data = self.model.createData(), pin.GeometryData(self.geometry)
        keep = [i for i, shape in enumerate(self.shapes) if shape]
        out = np.empty((len(configurations), len(keep), 7))
        for k, q in enumerate(np.asarray(configurations, dtype=float)):
            pin.forwardKinematics(self.model, data, q)
            pin.updateGeometryPlacements(self.model, data, self.geometry, geometry_data)
            for j, i in enumerate(keep):
                out[k, j] = pin.SE3ToXYZQUAT(geometry_data.oMg[i])
        return out

    @property
    def drawn(self) -> list[dict[str, Any]]:
        """The shapes the page draws, in the order of :meth:`poses`."""
        return [shape for shape in self.shapes if shape]


def _package_dirs(path: Path) -> list[str]:
    """Where ``package://`` meshes of a URDF may live: its folder and the folders above it."""
    return [str(p) for p in list(path.resolve().parents)[:6]]


def arm_geometry(robot: Robot, urdf: str | Path, kind: str = "visual") -> ArmGeometry:
    """Load the ``kind`` shapes of ``urdf`` for ``robot`` (loaded from the same URDF).

    Args:
        robot: The robot; joints off its chain are locked at their neutral position, as
            :meth:`Robot.from_urdf` locks them by default.
        urdf: URDF file, or the URDF text itself (a ``str`` that starts with ``<``).
        kind: ``"visual"`` or ``"collision"``.

    Raises:
        URDFError: The URDF's joints are not the robot's, or its meshes cannot be found.
        UnknownNameError: ``kind`` is neither.
    """
    if kind not in GEOMETRY_KINDS:
        raise UnknownNameError("geometry kind", kind, GEOMETRY_KINDS)
    text = isinstance(urdf, str) and urdf.lstrip().startswith("<")
    source = "<string>" if text else str(urdf)
    try:
        if text:
            full = pin.buildModelFromXML(str(urdf))
            geometry = pin.buildGeomFromUrdfString(full, str(urdf), GEOMETRY_KINDS[kind])
        else:
            path = Path(urdf)
            full = pin.buildModelFromUrdf(str(path))
            geometry = pin.buildGeomFromUrdf(
                full, str(path), GEOMETRY_KINDS[kind], package_dirs=_package_dirs(path)
            )
    except (RuntimeError, ValueError) as exc:
        raise URDFError(
            source, f"Pinocchio could not load its {kind} geometry ({exc}); check the mesh paths"
        ) from exc
    names = [str(n) for n in full.names]
    missing = [n for n in robot.joint_names if n not in names]
    if missing:
        raise URDFError(
            source, f"joints {missing} of robot {robot.name!r} are not in it; pass the robot's own URDF"
        )
    to_lock = [j for j in range(1, full.njoints) if names[j] not in robot.joint_names]
    if to_lock:
        full, geometry = pin.buildReducedModel(full, geometry, to_lock, pin.neutral(full))
    shapes, skipped = [], []
    for obj in geometry.geometryObjects:
        shape = _shape_json(obj)
        if shape:
            shape["fixed"] = obj.parentJoint == 0  # on the base: drawn once, for every arm
        else:
            skipped.append(str(obj.name))
        shapes.append(shape)
    return ArmGeometry(full, geometry, tuple(shapes), tuple(skipped))


def _shape_json(obj: pin.GeometryObject) -> dict[str, Any]:
    """The page's description of one shape, ``{}`` if the page cannot draw it."""
    shape = obj.geometry
    kind = type(shape).__name__
    rgba = [float(c) for c in obj.meshColor]
    if kind == "Box":
        return {"type": "box", "size": (2.0 * np.asarray(shape.halfSide)).tolist(), "rgba": rgba}
    if kind == "Cylinder":
        return {
            "type": "cylinder",
            "radius": float(shape.radius),
            "length": 2.0 * float(shape.halfLength),
            "rgba": rgba,
        }
    if kind == "Sphere":
        return {"type": "sphere", "radius": float(shape.radius), "rgba": rgba}
    mesh = Path(str(obj.meshPath))
    encoding = MESH_FORMATS.get(mesh.suffix.lower())
    if encoding is None or not mesh.is_file():
        return {}
    raw = mesh.read_bytes()
    data = (
        raw.decode("utf-8", errors="replace") if encoding == "text" else base64.b64encode(raw).decode("ascii")
    )
    return {
        "type": "mesh",
        "format": mesh.suffix.lower()[1:],
        "encoding": encoding,
        "data": data,
        "scale": [float(s) for s in obj.meshScale],
        "rgba": rgba,
    }
