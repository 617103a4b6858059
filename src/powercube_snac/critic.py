"""Takagi-Sugeno fuzzy critic: lambda_hat(k+1) = sum_i mu_i(x_c) W_i (K e) / sum_i mu_i (eq. 12).

The fuzzifier input is the tip position x_c, the critic input is K e. Zones are
Gaussians centred on a regular grid over a box; only the two nearest centres
per axis fire (8 rules in 3-D), found by arithmetic, so an evaluation costs the
same whatever the grid size. Positions outside the box are clamped to it.

Each zone holds an m x m matrix W_i, m the dimension of the critic's task
(:mod:`powercube_snac.tasks`): 3 for the tip position (the paper), 6 for the
pose, whose error ``e = [p_d - p, l log3(R_d R^T)]`` the zones weigh while they
stay over the tip position (the first three entries of the task value x).

Saved critics carry a SHA-256 checksum of every field, verified on load together
with shapes, dtypes, finiteness and identity (:mod:`powercube_snac.critic_file`).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import scipy.linalg

from . import paper
from .critic_file import check_weights, critic_arguments, read_fields, write_fields
from .critic_law import ZoneLaw
from .exceptions import (
    CriticFileError,
    InvalidInputError,
    RobotMismatchError,
    TaskMismatchError,
    UnknownNameError,
)
from .kernels import Kernel
from .kernels import numpy_ as numpy_kernel
from .tasks import Task, as_task
from .validation import as_box

#: sigma = spacing / this keeps a zone's membership at its neighbour's centre just under 5 %.
WIDTH_DIVISOR = 2.45
#: Corner offsets of the 8 firing rules, in the order weights are laid out.
CORNERS = np.array([[a, b, c] for a in (0, 1) for b in (0, 1) for c in (0, 1)])


@dataclass(frozen=True)
class Firing:
    """The rules that fire at some tip positions.

    Attributes:
        zones: Flat zone indices, shape ``(..., 8)``.
        weights: Normalised memberships mu_i / sum mu, shape ``(..., 8)``.
        clamped: Whether the position was outside the box, shape ``(...)``.
    """

    zones: np.ndarray
    weights: np.ndarray
    clamped: np.ndarray


class FuzzyCritic(ZoneLaw):
    """The SNAC critic network of Section V-A.

    Attributes:
        weights: Local costate matrices W_i, shape ``(gx, gy, gz, m, m)``.
        task: The task whose error the critic weighs (:mod:`powercube_snac.tasks`).
        dim: m, the task's dimension (3 for the position, 6 for the pose).
        lower: Lower corner of the zone box [m].
        upper: Upper corner of the zone box [m].
        grid: Centres per axis, shape ``(3,)``.
        width: Gaussian widths sigma per axis [m].
        feedback_gain: K; the critic input is ``K e``.
        cost: ``{"name": ..., "params": {...}}`` of the cost it was trained for.
        robot_identity: Hash of the kinematic chain it was trained on (``Robot.identity``).
        robot_name: Name of that robot.
        info: Free-form metadata (training report, seed, ...), JSON-serialisable.
        clamped_count: Evaluations so far whose position was outside the box.
        version: Bumped by every :meth:`update`; bump it after editing
            :attr:`weights` in place, so the hot path regroups them.
    """

    def __init__(
        self,
        weights: np.ndarray,
        lower: object = paper.CUBE_LOWER,
        upper: object = paper.CUBE_UPPER,
        *,
        width: object | None = None,
        feedback_gain: float = paper.K_QUADRATIC,
        cost: dict[str, Any] | None = None,
        robot_identity: str = "",
        robot_name: str = "",
        info: dict[str, Any] | None = None,
        task: str | Task | dict[str, Any] = "position",
    ) -> None:
        """Create a critic from its weights.

        Args:
            weights: Shape ``(gx, gy, gz, m, m)``, at least 2 centres per axis,
                m the dimension of ``task``.
            lower: Lower box corner [m], default the paper's cube.
            upper: Upper box corner [m].
            width: Gaussian sigma per axis [m]; default ``spacing / 2.45``.
            feedback_gain: K in (0, 1].
            cost: Name and parameters of the cost the weights belong to.
            robot_identity: ``Robot.identity`` of the robot they belong to.
            robot_name: Its name, for messages.
            info: Metadata kept in the saved file.
            task: The task (a :class:`~powercube_snac.tasks.Task`, its name or its
                ``params()``): ``"position"`` (the default) or ``"pose"``.

        Raises:
            InvalidInputError: Weights of another shape than the task's, not
                finite, K outside (0, 1], or a bad box or width.
            UnknownNameError: An unknown task name.
        """
        self.task = as_task(task)
        m = self.dim = self.task.dim
        weights = check_weights(weights, self.task.name, m, feedback_gain)
        self.lower, self.upper = as_box(lower, upper, "critic box")
        self.grid = np.array(weights.shape[:3])
        self.spacing = (self.upper - self.lower) / (self.grid - 1)
        if width is None:
            self.width = self.spacing / WIDTH_DIVISOR
        else:
            self.width = np.array(width, dtype=float).reshape(3)
            if not (np.isfinite(self.width).all() and np.all(self.width > 0)):
                raise InvalidInputError(f"widths must be positive, got {self.width}")
        self.feedback_gain = float(feedback_gain)
        self.cost = cost or {}
        self.robot_identity = robot_identity
        self.robot_name = robot_name
        self.info = info or {}
        self.clamped_count = 0
        self.weights = weights
        # Membership exponent per axis in units of the spacing: mu = exp(-a u^2).
        self._exponent = self.spacing**2 / (2.0 * self.width**2)
        self._inv_spacing = 1.0 / self.spacing
        self._top = (self.grid - 1).astype(float)
        self._last_cell = self.grid - 2
        self._strides = np.array([self.grid[1] * self.grid[2], self.grid[2], 1])
        self._corner_offsets = CORNERS @ self._strides
        # Single-point hot path (powercube_snac.kernels): the per-axis numbers in
        # one vector, and the weights regrouped per cell (see kernel_inputs).
        self._kernel_params = np.concatenate([self.lower, self._inv_spacing, self._top, self._exponent])
        self._kernel_params.setflags(write=False)
        self.version = 0
        self._point_costate = numpy_kernel.costate
        self._cells_version = -1
        self._cells: np.ndarray = np.empty((0, 8, m * m))

    # -- construction ---------------------------------------------------------------
    @classmethod
    def uniform(
        cls, W: np.ndarray, grid: int | tuple[int, int, int] = paper.GRID, **kwargs: Any
    ) -> FuzzyCritic:
        """A critic whose zones all hold the same m x m matrix ``W`` (m of ``kwargs["task"]``)."""
        shape = (grid, grid, grid) if isinstance(grid, int) else tuple(grid)
        W = np.asarray(W, dtype=float)
        m = as_task(kwargs.get("task", "position")).dim
        if W.shape != (m, m):
            raise InvalidInputError(f"W must be {m} x {m} for this task, got {W.shape}")
        return cls(np.broadcast_to(W, (*shape, m, m)).copy(), **kwargs)

    @property
    def zone_count(self) -> int:
        """Number of zones (rules)."""
        return int(np.prod(self.grid))

    @property
    def flat_weights(self) -> np.ndarray:
        """Writable view of the weights as ``(zones, m, m)``."""
        return self.weights.reshape(-1, self.dim, self.dim)

    def centres(self) -> np.ndarray:
        """Zone centres [m], shape ``(zones, 3)``, in flat-index order."""
        axes = [np.linspace(self.lower[j], self.upper[j], self.grid[j]) for j in range(3)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)

    # -- evaluation -----------------------------------------------------------------
    def firing(self, x: np.ndarray) -> Firing:
        """Zones and normalised memberships of the 8 rules firing at the tip position(s) ``x``.

        ``x`` has shape ``(..., 3)``, or ``(..., m)``: a task value whose first
        three entries are the tip position.
        """
        t = (np.asarray(x, dtype=float)[..., :3] - self.lower) * self._inv_spacing
        clamped = np.any((t < 0.0) | (t > self._top), axis=-1)
        t = np.clip(t, 0.0, self._top)
        cell = np.minimum(t.astype(np.int64), self._last_cell)
        u = t - cell
        near, far = np.exp(-self._exponent * u**2), np.exp(-self._exponent * (1.0 - u) ** 2)
        total = near + far
        pair = np.stack([near / total, far / total], axis=-1)  # (..., 3, 2)
        weights = (
            pair[..., 0, :, None, None] * pair[..., 1, None, :, None] * pair[..., 2, None, None, :]
        ).reshape(*t.shape[:-1], 8)
        zones = (cell @ self._strides)[..., None] + self._corner_offsets
        return Firing(zones, weights, clamped)

    def costate(self, x: np.ndarray, e: np.ndarray) -> np.ndarray:
        """lambda_hat(k+1) at tip position(s) ``x`` and error(s) ``e`` [m], eq. (12).

        Works on one point (``e`` of shape ``(m,)``, ``x`` of ``(3,)`` or
        ``(m,)``) or a batch (``(..., m)``). Counts clamped positions in
        :attr:`clamped_count`.
        """
        firing = self.firing(x)
        self.clamped_count += int(np.count_nonzero(firing.clamped))
        return self.costate_from_firing(firing, e)

    def costate_point(self, x: np.ndarray, e: np.ndarray) -> np.ndarray:
        """lambda_hat(k+1) at one tip position ``x`` (or task value) and error ``e``, without batch machinery.

        Same value as :meth:`costate` (to rounding): per-axis arithmetic on
        Python floats finds the cell and the two memberships, and one product
        with the cell's 8 regrouped matrices (K folded in) gives lambda_hat
        (``powercube_snac.kernels.numpy_.costate``). Counts clamping.
        """
        params, cells = self.kernel_inputs()
        lam, clamped = self._point_costate(params, cells, np.asarray(x, dtype=float), e)
        if clamped:
            self.clamped_count += 1
        return lam

    def kernel_inputs(self) -> tuple[np.ndarray, np.ndarray]:
        """What a hot-path kernel needs: ``(params, cells)`` for the current weights.

        ``params`` is ``[lower, 1 / spacing, cells per axis, exponent]`` (3 each),
        ``cells[c, r]`` the flattened ``K W`` (m * m) of corner r of cell c, rebuilt
        whenever :attr:`version` changed since the last call (so training and
        online updates through :meth:`update` are always seen).
        """
        if self._cells_version != self.version:
            self._rebuild_cells()
        return self._kernel_params, self._cells

    def _rebuild_cells(self) -> None:
        """Regroup K W_i by cell: ``cells[c, r]`` is corner r of cell c, flattened."""
        gx, gy, gz = (int(g) - 1 for g in self.grid)
        size = self.dim * self.dim
        W = self.feedback_gain * self.weights
        cells = np.empty((gx, gy, gz, 8, size))
        for r, (a, b, c) in enumerate(CORNERS):
            cells[:, :, :, r, :] = W[a : a + gx, b : b + gy, c : c + gz].reshape(gx, gy, gz, size)
        self._cells = cells.reshape(gx * gy * gz, 8, size)
        self._cells_version = self.version

    def costate_from_firing(self, firing: Firing, e: np.ndarray) -> np.ndarray:
        """lambda_hat for precomputed firing rules."""
        M = np.einsum("...r,...rij->...ij", firing.weights, self.flat_weights[firing.zones])
        return np.einsum("...ij,...j->...i", M, self.feedback_gain * np.asarray(e, dtype=float))

    def firing_and_costate(self, x: np.ndarray, e: np.ndarray, kernel: Kernel) -> tuple[Firing, np.ndarray]:
        """:meth:`firing` and :meth:`costate_from_firing` of a batch in one ``kernel.costate_batch`` call.

        The same numbers as those two methods (the numpy kernel's expressions are
        theirs; the compiled kernel's follow numpy's order of operations, tested bit
        for bit on training batches). Nothing is counted in :attr:`clamped_count`.

        Args:
            x: Task values whose first three entries are the tip position [m], ``(B, >= 3)``.
            e: Errors e(k), ``(B, m)``.
            kernel: The backend (``powercube_snac.kernels``).

        Returns:
            The firing rules at ``x`` and lambda_hat(k+1), ``(B, m)``.
        """
        n = len(x)
        zones, memberships = np.empty((n, 8), dtype=np.int64), np.empty((n, 8))
        clamped, lam = np.empty(n, dtype=bool), np.empty((n, self.dim))
        weights, gain = self.flat_weights, self.feedback_gain
        kernel.costate_batch(self._kernel_params, weights, x, e, gain, zones, memberships, clamped, lam)
        return Firing(zones, memberships, clamped), lam

    def update(
        self,
        firing: Firing,
        e: np.ndarray,
        residual: np.ndarray,
        step: np.ndarray,
        kernel: Kernel | None = None,
    ) -> None:
        """Gradient step on the firing zones toward ``lambda_hat + residual``.

        For one sample, ``W_r += step * w_r * residual (K e)^T`` descends
        1/2 ||lambda_d - lambda_hat||^2 (``residual = lambda_d - lambda_hat``).
        Batches (``(B, ...)``) add their samples' steps zone by zone, in one
        ``kernel.update_batch`` call (the numpy kernel by default).

        Args:
            firing: Firing rules at the samples' positions, ``(B, 8)`` (or ``(8,)``: one sample).
            e: Errors e(k), ``(B, m)``.
            residual: lambda_d(k+1) - lambda_hat(k+1), ``(B, m)``.
            step: Step size per sample, ``(B,)`` (learning rate, maybe normalised).
            kernel: The backend (``powercube_snac.kernels``); ``None``: the numpy kernel.
        """
        m = self.dim
        (numpy_kernel.KERNEL if kernel is None else kernel).update_batch(
            self.flat_weights,
            np.asarray(firing.zones).reshape(-1, 8),
            np.asarray(firing.weights, dtype=float).reshape(-1, 8),
            np.asarray(e, dtype=float).reshape(-1, m),
            np.asarray(residual, dtype=float).reshape(-1, m),
            np.asarray(step, dtype=float).reshape(-1),
            self.feedback_gain,
        )
        self.version += 1

    # -- persistence ----------------------------------------------------------------
    def save(self, path: str | Path, *, key: bytes | str | None = None) -> Path:
        """Write the critic to an ``.npz`` file, atomically (temporary file + rename).

        Args:
            path: The file.
            key: If given (at least 16 bytes), sign the file with it (HMAC-SHA256),
                so that :meth:`load` with the same key can tell it was not edited
                by someone without the key.

        Returns:
            The path written.

        Raises:
            InvalidInputError: The critic names no robot (:meth:`load` would refuse the file).
        """
        if not self.robot_identity:
            raise InvalidInputError(
                "a saved critic names the robot it was trained for: set critic.robot_identity = "
                "robot.identity (and robot_name) first; SNAC.save and ps.train do"
            )
        payload = {
            "weights": self.weights,
            "lower": self.lower,
            "upper": self.upper,
            "width": self.width,
            "feedback_gain": np.array(self.feedback_gain),
            "cost": np.array(json.dumps(self.cost, sort_keys=True)),
            "robot_identity": np.array(self.robot_identity),
            "robot_name": np.array(self.robot_name),
            "info": np.array(json.dumps(self.info, sort_keys=True)),
            "task": np.array(json.dumps(self.task.params(), sort_keys=True)),
        }
        return write_fields(path, payload, key=key)

    @classmethod
    def load(
        cls,
        path: str | Path,
        *,
        robot_identity: str | None = None,
        task: str | Task | dict[str, Any] | None = None,
        require_checksum: bool = True,
        key: bytes | str | None = None,
    ) -> FuzzyCritic:
        """Read a critic written by :meth:`save`, validating every field.

        Checks, in order (:mod:`powercube_snac.critic_file`): a readable ``.npz``,
        the fields and the format, each field's dtype and shape, the SHA-256
        checksum, then the contents (cost, info and task as JSON objects, finite
        weights of the task's shape, a box, K in (0, 1]), the robot identity and
        the task. A file without a ``task`` field (written before pose tasks) is a
        position critic.

        Args:
            path: The ``.npz`` file.
            robot_identity: If given, the ``Robot.identity`` the critic must belong to.
            task: If given, the task (or its name or ``params()``) the critic must be for.
            require_checksum: Refuse a file without a checksum (written before
                checksums were added). Pass ``False`` once for such a file you
                trust, and :meth:`save` it again.
            key: If given, accept only a file signed with this key (:meth:`save`).

        The checksum catches corruption, not a file edited on purpose (whoever
        edits it can recompute it); a signature made with a shared ``key`` does.
        Whatever the file holds, nothing is decompressed beyond the size a critic
        of at most 64 centres per axis needs.

        Raises:
            CriticFileError: Missing, corrupt (checksum mismatch), too large,
                foreign, or (with a ``key``) not signed with it.
            RobotMismatchError: Trained for another kinematic chain.
            TaskMismatchError: Trained for another task than ``task``.
        """
        if not isinstance(path, (str, os.PathLike)):
            raise CriticFileError(repr(path), "a critic file is named by a path (str or pathlib.Path)")
        path = Path(path)
        fields = read_fields(path, require_checksum=require_checksum, key=key)
        try:
            critic = cls(**critic_arguments(path, fields))
        except (InvalidInputError, UnknownNameError) as exc:
            raise CriticFileError(str(path), f"invalid contents ({exc}); retrain it") from exc
        if not critic.robot_identity:
            raise CriticFileError(
                str(path),
                "names no robot (its robot identity is empty); a saved critic must: retrain or re-save it",
            )
        if robot_identity is not None and critic.robot_identity != robot_identity:
            raise RobotMismatchError(
                f"critic {path} was trained for robot {critic.robot_name!r} (chain {critic.robot_identity}), "
                f"not for this robot (chain {robot_identity}); train one for it with "
                "ps.train or `python -m powercube_snac.training --urdf ...`"
            )
        if task is not None:
            critic.check_task(task, source=f"critic {path}")
        return critic

    def check_task(self, task: str | Task | dict[str, Any], *, source: str = "the critic") -> None:
        """Refuse a task other than the critic's own.

        Raises:
            TaskMismatchError: ``task`` (or its parameters) differs from :attr:`task`.
            UnknownNameError: An unknown task name.
        """
        wanted = as_task(task)
        if wanted != self.task:
            raise TaskMismatchError(repr(self.task), repr(wanted), source)


def riccati_weights(J: np.ndarray, R: np.ndarray, Q: np.ndarray | None = None) -> np.ndarray:
    """Optimal critic of the linearised problem, eq. (10): W = (I + P B R^-1 B^T)^-1 P A.

    With A = I and B = -J (eq. 5); P solves the discrete algebraic Riccati
    equation (``scipy.linalg.solve_discrete_are``).

    Args:
        J: Task Jacobian, shape ``(m, nq)``: the positional one ``(3, nq)``, or
            the pose task's ``[J_v; l J_w]`` ``(6, nq)``.
        R: Diagonal of the input weight, shape ``(nq,)``.
        Q: State weight, the m x m identity by default.

    Returns:
        W, shape ``(m, m)``.
    """
    J = np.asarray(J, dtype=float)
    R = np.asarray(R, dtype=float)
    m = J.shape[0]
    Q = np.eye(m) if Q is None else np.asarray(Q, dtype=float)
    A, B = np.eye(m), -J
    P = scipy.linalg.solve_discrete_are(A, B, Q, np.diag(R))
    return np.linalg.solve(np.eye(m) + P @ B @ np.diag(1.0 / R) @ B.T, P @ A)


def membership_at_neighbour(critic: FuzzyCritic) -> np.ndarray:
    """Membership of each axis' Gaussian at the neighbouring centre (< 0.05 by default)."""
    return np.exp(-critic._exponent)
