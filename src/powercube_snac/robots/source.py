"""What a robot was built from: its URDF text, SRDF and how the chain was cut out.

:class:`RobotSource` is the recipe :meth:`Robot.from_urdf` records, so that the
collision geometry (:mod:`powercube_snac.robots.collision`) is read from the
same files and reduced the same way as the kinematics, and so that a cost that
needs the robot's geometry can be saved and rebuilt (:meth:`to_json`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..exceptions import InvalidInputError, URDFError

#: Version of :meth:`RobotSource.to_json`'s object.
SOURCE_VERSION = 1


@dataclass(frozen=True)
class RobotSource:
    """The files and choices a :class:`~powercube_snac.Robot` was built from.

    Attributes:
        urdf: The URDF text.
        tip: Tip frame name.
        name: Robot name.
        locked: ``(joint name, position)`` of joints off the chain whose
            positions were given (the others are locked at neutral).
        srdf: The SRDF text (self-collision pairs to ignore), if the arm has one.
        package_dirs: Folders where ``package://`` mesh paths are looked up
            (machine-specific, so not part of :meth:`to_json`).
    """

    urdf: str
    tip: str
    name: str
    locked: tuple[tuple[str, float], ...] = ()
    srdf: str | None = None
    package_dirs: tuple[str, ...] = ()

    def to_json(self) -> str:
        """A canonical JSON text of everything but :attr:`package_dirs` (they depend on the machine)."""
        return json.dumps(
            {
                "version": SOURCE_VERSION,
                "urdf": self.urdf,
                "tip": self.tip,
                "name": self.name,
                "locked": [[joint, value] for joint, value in self.locked],
                "srdf": self.srdf,
            },
            sort_keys=True,
        )

    @classmethod
    def from_json(cls, text: str, package_dirs: tuple[str, ...] = ()) -> RobotSource:
        """Read :meth:`to_json`'s text.

        Args:
            text: The JSON text.
            package_dirs: Where to look up ``package://`` meshes on this machine.

        Raises:
            URDFError: Not a robot source of this version.
        """
        try:
            data: Any = json.loads(text)
        except (TypeError, ValueError) as exc:
            raise URDFError("<robot source>", f"not JSON text ({exc})") from exc
        fields = {"version", "urdf", "tip", "name", "locked", "srdf"}
        if not isinstance(data, dict) or set(data) != fields or data["version"] != SOURCE_VERSION:
            raise URDFError(
                "<robot source>",
                f"expected a JSON object with the fields {sorted(fields)} and version {SOURCE_VERSION}; "
                "save the cost again with this version",
            )
        text_fields = (data["urdf"], data["tip"], data["name"])
        locked = data["locked"]
        if not all(isinstance(v, str) for v in text_fields) or not (
            data["srdf"] is None or isinstance(data["srdf"], str)
        ):
            raise URDFError("<robot source>", "urdf, tip and name must be strings, srdf a string or null")
        if not isinstance(locked, list) or not all(
            isinstance(p, list) and len(p) == 2 and isinstance(p[0], str) and isinstance(p[1], (int, float))
            for p in locked
        ):
            raise URDFError("<robot source>", "locked must be a list of [joint name, position] pairs")
        return cls(
            urdf=data["urdf"],
            tip=data["tip"],
            name=data["name"],
            locked=tuple((str(j), float(v)) for j, v in locked),
            srdf=data["srdf"],
            package_dirs=tuple(package_dirs),
        )


def read_text(path: Path) -> str:
    """The UTF-8 text of a URDF or SRDF file.

    Raises:
        URDFError: No such file, or not UTF-8 text.
    """
    if not path.is_file():
        raise URDFError(str(path), "no such file; check the path")
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise URDFError(str(path), f"cannot read it as UTF-8 text ({exc})") from exc


def locked_items(locked: Mapping[str, float] | None) -> tuple[tuple[str, float], ...]:
    """``locked`` as the ``(joint name, position)`` pairs of :attr:`RobotSource.locked`.

    Raises:
        InvalidInputError: Not a mapping of names to numbers.
    """
    try:
        items = tuple((str(joint), float(value)) for joint, value in (locked or {}).items())
    except (AttributeError, TypeError, ValueError) as exc:
        raise InvalidInputError(f"locked must map joint names to positions, got {locked!r}") from exc
    bad = [joint for joint, value in items if not math.isfinite(value)]
    if bad:
        raise InvalidInputError(f"locked positions must be finite numbers; {bad} are not")
    return items
