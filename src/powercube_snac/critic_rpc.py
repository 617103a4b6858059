"""The Rayleigh-premise Chebyshev critic ("rpc", issue 22): the Riccati start made exact per state.

With M = J R^-1 J^T (m x m) at the current configuration, the local LQR
costate of the linearised step is ``w(M) e``, ``w(mu) = (sqrt(1 + 4 / mu) - 1) / 2``
(the matrix function behind :func:`~powercube_snac.critic.riccati_weights`).
This critic evaluates a fitted polynomial of it, with no inverse and no
factorisation per step::

    rho        = e^T M e / e^T e                          (the error's Rayleigh quotient)
    lambda_hat = sum_j psi_j(log10 rho) sum_k c_jk T_k(2 M / s - I) e
    dtheta     = R^-1 J^T lambda_hat                      (eq. 13)

``T_k`` are Chebyshev polynomials (evaluated by Clenshaw's recurrence, d
products M b), ``s`` a fixed scale, ``psi_j`` Gaussian memberships of the
paper's shape (:data:`~powercube_snac.critic.WIDTH_DIVISOR`) over evenly spaced
centres of log10 rho (two fire; outside the centres the nearest pair is used).
The coefficients come from a constrained least-squares fit, not from eq. (9)
(:mod:`powercube_snac.training.rpc_fit`). A joint at its hardware limit whose
step points past it is blocked: its R^-1 is set to 0 and the law evaluated again.

Files: :mod:`powercube_snac.critic_file` with ``kind = "rpc"``
(:func:`powercube_snac.critics.load_critic` reads either kind).
"""

from __future__ import annotations

import math
import os
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.polynomial import chebyshev

from .critic import WIDTH_DIVISOR
from .critic_file import check_owner, check_text_fields, identity_fields, read_fields, write_fields
from .critic_law import StepLaw
from .exceptions import (
    CriticFileError,
    InvalidInputError,
    TaskMismatchError,
    UnknownNameError,
)
from .kernels import Kernel
from .kernels.numpy_rpc import rpc_costate, rpc_params, rpc_step, zone_blend
from .tasks import Task, as_task
from .validation import as_box

if TYPE_CHECKING:
    from .robots.robot import Robot

#: The file kind of this critic (``critic_file``'s ``kind`` field).
KIND = "rpc"
#: Largest polynomial degree and number of zones a critic may have.
MAX_DEGREE = 32
MAX_ZONES = 64
#: Largest |coefficient|: a step of such a critic would turn a joint by thousands of radians.
MAX_COEFFICIENT = 1e6
#: A joint within this of a hardware limit [rad] counts as at it (the blocked-joint rule).
LIMIT_TOLERANCE = 1e-9
_EXPONENT = WIDTH_DIVISOR**2 / 2.0


class RpcCritic:
    """The Rayleigh-premise Chebyshev critic (see the module docstring).

    Attributes:
        coefficients: ``c_jk``, shape ``(zones, degree + 1)``.
        centres: The zones' centres in log10 rho, evenly spaced, shape ``(zones,)``.
        scale: s: the polynomials are in ``2 M / s - I``.
        degree: d, the polynomials' degree.
        task: The task whose error the critic weighs.
        dim: m, the task's dimension.
        lower: Lower corner of the box the fit sampled tips in [m].
        upper: Upper corner [m].
        cost: ``{"name": ..., "params": {...}}`` of the cost it was fitted for.
        robot_identity: ``Robot.identity`` of the robot it was fitted for.
        robot_name: Its name.
        info: Free-form metadata (the fit's settings and report), JSON-serialisable.
        clamped_count: Always 0: the critic has no box to leave (kept for the experiments' counters).
        kernel_params: The numbers ``Kernel.rpc_law`` reads besides the coefficients
            (:func:`~powercube_snac.kernels.numpy_rpc.rpc_params`).
    """

    kind = KIND
    #: Fitted by least squares (:mod:`powercube_snac.training.rpc_fit`), never updated by eq. (9).
    trainable = False

    def __init__(
        self,
        coefficients: object,
        centres: object,
        scale: float,
        *,
        task: str | Task | dict[str, Any] = "pose",
        lower: object,
        upper: object,
        cost: dict[str, Any] | None = None,
        robot_identity: str = "",
        robot_name: str = "",
        info: dict[str, Any] | None = None,
    ) -> None:
        """Create a critic from its coefficients.

        Raises:
            InvalidInputError: Coefficients not ``(zones, degree + 1)`` with 2 <= zones <= 64 and
                1 <= degree <= 32, not finite or too large; centres not evenly increasing; a
                scale that is not positive; a bad box.
            UnknownNameError: An unknown task name.
        """
        self.task = as_task(task)
        self.dim = self.task.dim
        self.coefficients = _checked_coefficients(coefficients)
        self.centres = _checked_centres(centres, len(self.coefficients))
        scale = float(scale)
        if not (math.isfinite(scale) and scale > 0.0):
            raise InvalidInputError(f"the scale s of an rpc critic must be a positive number, got {scale}")
        self.scale = scale
        self.degree = self.coefficients.shape[1] - 1
        self.lower, self.upper = as_box(lower, upper, "rpc critic box")
        self.cost = cost or {}
        self.robot_identity, self.robot_name = robot_identity, robot_name
        self.info = info or {}
        self.clamped_count = 0
        self.kernel_params = rpc_params(self.centres, self.scale, _EXPONENT)

    # -- evaluation -----------------------------------------------------------------
    def zone_coefficients(self, rho: float) -> list[float]:
        """The blended coefficients ``sum_j psi_j(log10 rho) c_j`` (the two firing zones)."""
        blended: list[float] = zone_blend(self.kernel_params, self.coefficients, rho).tolist()
        return blended

    def costate(self, J: np.ndarray, inverse_R: np.ndarray, e: np.ndarray) -> np.ndarray:
        """lambda_hat for the task Jacobian ``J`` (m x nq), R^-1 ``(nq,)`` and error ``e`` ``(m,)``."""
        JR = J * inverse_R
        return rpc_costate(self.kernel_params, self.coefficients, JR @ J.T, e)

    def step(self, J: np.ndarray, inverse_R: np.ndarray, e: np.ndarray) -> np.ndarray:
        """Dtheta = R^-1 J^T lambda_hat (eq. 13) for ``J``, R^-1 and ``e``."""
        return rpc_step(self.kernel_params, self.coefficients, J, inverse_R, e)

    def snac_law(self, robot: Robot, kernel: Kernel, requested: str = "auto") -> StepLaw:
        """The SNAC step: :meth:`step`, then again with the blocked joints' R^-1 at 0 if any.

        One ``kernel.rpc_law`` call per step (every tier has it: ``requested``
        is any backend name); a joint within :data:`LIMIT_TOLERANCE` of a
        hardware limit counts as at it.
        """
        bounds = np.array([robot.lower + LIMIT_TOLERANCE, robot.upper - LIMIT_TOLERANCE])
        return partial(kernel.rpc_law, self.kernel_params, self.coefficients, bounds)

    def gains(self, mu: np.ndarray, rho: float) -> np.ndarray:
        """The task-space gain ``mu p(mu)`` of the blended polynomial at ``rho``, per eigenvalue ``mu``."""
        return np.asarray(mu) * chebyshev.chebval(
            2.0 * np.asarray(mu) / self.scale - 1.0, self.zone_coefficients(rho)
        )

    def check_task(self, task: str | Task | dict[str, Any], *, source: str = "the critic") -> None:
        """Refuse a task other than the critic's own.

        Raises:
            TaskMismatchError: ``task`` differs from :attr:`task`.
        """
        if as_task(task) != self.task:
            raise TaskMismatchError(repr(self.task), repr(as_task(task)), source)

    # -- persistence ----------------------------------------------------------------
    def save(self, path: str | Path, *, key: bytes | str | None = None) -> Path:
        """Write the critic (``kind = "rpc"``) atomically, checksummed (signed with a ``key``).

        Raises:
            InvalidInputError: The critic names no robot.
        """
        if not self.robot_identity:
            raise InvalidInputError(
                "a saved critic names the robot it was fitted for: set critic.robot_identity = "
                "robot.identity (and robot_name) first; SNAC.save and ps.train do"
            )
        own = {"kind": KIND, "coefficients": self.coefficients, "centres": self.centres, "scale": self.scale}
        payload = {**{k: np.asarray(v) for k, v in own.items()}, "lower": self.lower, "upper": self.upper}
        return write_fields(path, {**payload, **identity_fields(self)}, key=key)

    @classmethod
    def load(
        cls,
        path: str | Path,
        *,
        robot_identity: str | None = None,
        task: str | Task | dict[str, Any] | None = None,
        key: bytes | str | None = None,
    ) -> RpcCritic:
        """Read a critic written by :meth:`save`, validating every field (as ``FuzzyCritic.load``).

        Raises:
            CriticFileError: Missing, corrupt, foreign, of another kind, or invalid contents.
            RobotMismatchError: Fitted for another kinematic chain.
            TaskMismatchError: Fitted for another task than ``task``.
        """
        if not isinstance(path, (str, os.PathLike)):
            raise CriticFileError(repr(path), "a critic file is named by a path (str or pathlib.Path)")
        path = Path(path)
        fields = read_fields(path, kind=KIND, key=key)
        text = check_text_fields(path, fields)
        try:
            critic = cls(
                fields["coefficients"],
                fields["centres"],
                float(fields["scale"]),
                lower=fields["lower"],
                upper=fields["upper"],
                robot_identity=str(fields["robot_identity"]),
                robot_name=str(fields.get("robot_name", "")),
                **text,
            )
        except (InvalidInputError, UnknownNameError) as exc:
            raise CriticFileError(str(path), f"invalid contents ({exc}); refit it") from exc
        check_owner(path, critic, robot_identity, "ps.train(robot, cost, task=..., critic='rpc')")
        if task is not None:
            critic.check_task(task, source=f"critic {path}")
        return critic


def _checked_coefficients(values: object) -> np.ndarray:
    try:
        c = np.array(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"rpc critic coefficients must be numbers: {exc}") from exc
    if c.ndim != 2 or not (2 <= c.shape[0] <= MAX_ZONES and 2 <= c.shape[1] <= MAX_DEGREE + 1):
        raise InvalidInputError(
            f"rpc critic coefficients must have shape (zones, degree + 1) with 2 <= zones <= {MAX_ZONES} "
            f"and 1 <= degree <= {MAX_DEGREE}, got {c.shape}"
        )
    if not np.isfinite(c).all() or float(np.abs(c).max()) > MAX_COEFFICIENT:
        raise InvalidInputError(f"rpc critic coefficients must be finite and at most {MAX_COEFFICIENT:g}")
    return c


def _checked_centres(values: object, zones: int) -> np.ndarray:
    try:
        centres = np.array(values, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"rpc critic centres must be numbers: {exc}") from exc
    steps = np.diff(centres) if centres.shape == (zones,) else np.empty(0)
    if (
        centres.shape != (zones,)
        or not np.isfinite(centres).all()
        or not np.all(steps > 0.0)
        or not np.allclose(steps, steps[0], rtol=1e-9, atol=0.0)
    ):
        raise InvalidInputError(
            f"rpc critic centres must be {zones} finite, evenly increasing values of log10 rho, got {centres}"
        )
    return centres
