"""The arm's shapes from its URDF, and where Pinocchio puts them at every step."""

from __future__ import annotations

import base64
import re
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


#: ``package://NAME/...`` in a URDF: the package names its meshes come from.
_PACKAGE_URI = re.compile(r"package://([^/\s\"'<>]+)/")


def _package_dirs(path: Path) -> list[str]:
    """Where ``package://`` meshes of a URDF may live: its folder and the folders above it."""
    return [str(p) for p in list(path.resolve().parents)[:6]]


def mesh_roots(urdf: Path, text: str) -> list[Path]:
    """The folders a URDF's meshes may be read from: its own tree and the packages it names.

    A ``package://NAME/`` mesh lies in a folder ``NAME`` found by the package search
    (the URDF's folder and the folders above it); the URDF's own folder and the
    folders of the packages it names are the roots. Paths are resolved (symlinks
    followed), so a link out of a root leads out of it.
    """
    roots = [urdf.resolve().parent]
    for name in sorted(set(_PACKAGE_URI.findall(text))):
        roots += [Path(d) / name for d in _package_dirs(urdf) if (Path(d) / name).is_dir()]
    return [root.resolve() for root in roots]


def _check_mesh_paths(geometry: pin.GeometryModel, roots: list[Path] | None, source: str) -> None:
    """Refuse a mesh outside ``roots`` (``None``: any path allowed)."""
    if roots is None:
        return
    for obj in geometry.geometryObjects:
        mesh = str(obj.meshPath)
        if not mesh or type(obj.geometry).__name__ in ("Box", "Cylinder", "Sphere"):
            continue
        resolved = Path(mesh).resolve()
        if not any(resolved.is_relative_to(root) for root in roots):
            where = ", ".join(str(r) for r in roots) or "nowhere (the URDF was given as text)"
            raise URDFError(
                source,
                f"shape {obj.name!r} reads the mesh {resolved}, outside the URDF's folder and the "
                f"packages it names ({where}); move the mesh there, or pass "
                "meshes_anywhere=True (view: --meshes-anywhere) if you trust the URDF",
            )


def arm_geometry(
    robot: Robot, urdf: str | Path, kind: str = "visual", *, meshes_anywhere: bool = False
) -> ArmGeometry:
    """Load the ``kind`` shapes of ``urdf`` for ``robot`` (loaded from the same URDF).

    Meshes are read only from the URDF's own folder tree and from the folders of
    the packages its ``package://`` paths name (see :func:`mesh_roots`); a URDF
    given as text has no folder, so it may name no mesh file. A mesh elsewhere
    (an absolute path, ``../``, a symbolic link out of the tree) is refused
    unless ``meshes_anywhere`` is set.

    Args:
        robot: The robot; joints off its chain are locked at their neutral position, as
            :meth:`Robot.from_urdf` locks them by default.
        urdf: URDF file, or the URDF text itself (a ``str`` that starts with ``<``).
        kind: ``"visual"`` or ``"collision"``.
        meshes_anywhere: Read meshes from any path the URDF names (a URDF you trust).

    Raises:
        URDFError: The URDF's joints are not the robot's, its meshes cannot be found,
            or a mesh lies outside the URDF's tree and packages.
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
            roots: list[Path] = []
        else:
            path = Path(urdf)
            full = pin.buildModelFromUrdf(str(path))
            geometry = pin.buildGeomFromUrdf(
                full, str(path), GEOMETRY_KINDS[kind], package_dirs=_package_dirs(path)
            )
            roots = mesh_roots(path, path.read_text(encoding="utf-8", errors="replace"))
    except (RuntimeError, ValueError) as exc:
        raise URDFError(
            source, f"Pinocchio could not load its {kind} geometry ({exc}); check the mesh paths"
        ) from exc
    _check_mesh_paths(geometry, None if meshes_anywhere else roots, source)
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
