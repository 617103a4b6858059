"""The "real" PowerCube of the Section VII experiment: the DH model with kinematic errors.

The paper blames its larger real-robot tracking errors on "model
inaccuracies". In simulation the real arm is a second :class:`Robot` built from
perturbed DH rows (with :func:`powercube_snac.robots.urdf.dh_urdf`) whose joints also
have zero offsets: the encoder reads theta while the joint sits at
theta + delta. The controller keeps planning on the nominal ``powercube()``.

Default errors (:data:`DEFAULT_KINEMATIC_ERROR`), the size of an uncalibrated
arm assembled from modules:

* link offsets d_i: (+2, 0, -3, 0, +2, 0, +5) mm (the last one: the centre of
  the red tape sits 5 mm beyond the nominal tip along the tool);
* link lengths a_i: (0, +1, 0, -1, 0, +1, 0) mm (module misalignment);
* twists alpha_i: (+0.1, -0.1, +0.1, -0.1, +0.1, -0.1, 0) deg;
* joint zero offsets delta_i: (+0.3, -0.5, +0.4, +0.5, -0.3, +0.4, 0) deg.

Together they put the real tip 11.4 mm from where the model says at the start
of the ellipse, and 9 to 12 mm from it along the ellipse.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, replace

import numpy as np

from ..exceptions import InvalidInputError
from .dh import DHLink
from .powercube import POWERCUBE_DH, TIP
from .robot import Robot
from .urdf import dh_urdf, urdf_string

_DEG = math.pi / 180.0


def _vector(values: Sequence[float], n: int, name: str) -> tuple[float, ...]:
    out = tuple(float(v) for v in values)
    if len(out) != n or not all(math.isfinite(v) for v in out):
        raise InvalidInputError(f"{name} needs {n} finite values (one per DH row), got {values!r}")
    return out


@dataclass(frozen=True)
class KinematicError:
    """How the real arm differs from its DH model, per DH row.

    Attributes:
        d: Errors of the link offsets d_i [m].
        a: Errors of the link lengths a_i [m].
        alpha: Errors of the twists alpha_i [rad].
        joint_offset: Joint zero offsets delta_i [rad]: the real joint angle is
            the commanded (encoder) angle plus delta_i.
    """

    d: tuple[float, ...]
    a: tuple[float, ...]
    alpha: tuple[float, ...]
    joint_offset: tuple[float, ...]

    def __post_init__(self) -> None:
        """Check that every field has one finite value per row."""
        n = len(self.d)
        for name in ("d", "a", "alpha", "joint_offset"):
            object.__setattr__(self, name, _vector(getattr(self, name), n, name))

    @classmethod
    def zero(cls, rows: int) -> KinematicError:
        """No error (the real arm is the model)."""
        return cls((0.0,) * rows, (0.0,) * rows, (0.0,) * rows, (0.0,) * rows)

    @property
    def rows(self) -> int:
        """Number of DH rows."""
        return len(self.d)

    def scaled(self, factor: float) -> KinematicError:
        """Every error multiplied by ``factor`` (0 gives the exact model)."""
        if not (math.isfinite(factor) and factor >= 0.0):
            raise InvalidInputError(f"the scale of the kinematic error must be >= 0, got {factor}")
        return KinematicError(
            *(tuple(factor * v for v in getattr(self, n)) for n in ("d", "a", "alpha", "joint_offset"))
        )

    def to_json(self) -> dict[str, list[float]]:
        """The errors in mm and degrees, for reports."""
        return {
            "d_mm": [1e3 * v for v in self.d],
            "a_mm": [1e3 * v for v in self.a],
            "alpha_deg": [v / _DEG for v in self.alpha],
            "joint_offset_deg": [v / _DEG for v in self.joint_offset],
        }


#: Default errors of the simulated real PowerCube (module docstring).
DEFAULT_KINEMATIC_ERROR = KinematicError(
    d=tuple(v * 1e-3 for v in (2.0, 0.0, -3.0, 0.0, 2.0, 0.0, 5.0)),
    a=tuple(v * 1e-3 for v in (0.0, 1.0, 0.0, -1.0, 0.0, 1.0, 0.0)),
    alpha=tuple(v * _DEG for v in (0.1, -0.1, 0.1, -0.1, 0.1, -0.1, 0.0)),
    joint_offset=tuple(v * _DEG for v in (0.3, -0.5, 0.4, 0.5, -0.3, 0.4, 0.0)),
)


def perturbed_rows(rows: Sequence[DHLink], error: KinematicError) -> tuple[DHLink, ...]:
    """DH rows with ``error`` added to d, a and alpha (joint limits unchanged)."""
    if error.rows != len(rows):
        raise InvalidInputError(f"the kinematic error has {error.rows} rows, the DH table {len(rows)}")
    return tuple(
        replace(row, d=row.d + dd, a=row.a + da, alpha=row.alpha + dalpha)
        for row, dd, da, dalpha in zip(rows, error.d, error.a, error.alpha)
    )


def perturbed_robot(
    rows: Sequence[DHLink], error: KinematicError, *, name: str = "real-arm", tip: str = "tip"
) -> Robot:
    """The real arm: DH ``rows`` with ``error``, built with ``dh_urdf`` and loaded by Pinocchio.

    A joint offset delta_i turns Rz(theta_i) into Rz(theta_i + delta_i) =
    Rz(delta_i) Rz(theta_i), so it is folded into joint i's URDF origin; the
    robot then takes encoder angles, as the controller's commands are.
    """
    urdf = dh_urdf(perturbed_rows(rows, error), name=name, tip=tip)
    for joint, delta in zip(urdf.robot.joints, error.joint_offset):
        c, s = math.cos(delta), math.sin(delta)
        joint.origin = joint.origin @ np.array(
            [[c, -s, 0.0, 0.0], [s, c, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]]
        )
    return Robot.from_urdf_string(urdf_string(urdf), tip=tip, name=name)


def real_powercube(error: KinematicError = DEFAULT_KINEMATIC_ERROR) -> Robot:
    """The simulated real PowerCube: Tables I and II with ``error`` (default: module docstring)."""
    return perturbed_robot(POWERCUBE_DH, error, name="powercube-real", tip=TIP)


def model_error(model: Robot, real: Robot, configurations: np.ndarray) -> np.ndarray:
    """Real tip minus model tip [m] at encoder configurations ``(n, nq)`` -> ``(n, 3)``."""
    return real.positions(configurations) - model.positions(configurations)
