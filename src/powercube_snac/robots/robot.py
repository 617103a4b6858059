"""A serial chain of any URDF, seen by its tip position: q -> (x, J).

Kinematics come from Pinocchio. The model is reduced to the joints that move
the tip frame (gripper fingers, other branches are locked), so ``nq`` counts
only the chain's joints.

A robot is safe to share between threads: Pinocchio's workspace (``pin.Data``)
is kept per thread, made on a thread's first call, so interleaved calls never
mix configurations.
"""

from __future__ import annotations

import hashlib
import math
import os
import threading
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import (
    InvalidInputError,
    JointLimitError,
    TipFrameError,
    URDFError,
    WorkspaceError,
)
from ..validation import as_real_array, as_vector
from .chain import chain_reduction, tip_frame_id
from .pose_pass import PosePass
from .sampling import sample_configurations
from .source import RobotSource, locked_items, read_text
from .urdf_tree import check_joint_tree

_ONE_DOF_JOINTS = ("JointModelR", "JointModelP")  # revolute / prismatic, any axis
_LIMIT_MAGNITUDE = 1e3  # a URDF "limit" beyond this is a placeholder for "none"


class Robot:
    """Tip-position kinematics of a serial chain, computed by Pinocchio.

    Build it with :meth:`from_urdf` (or :func:`powercube_snac.powercube`).
    Every method may be called from several threads at once: each thread
    computes in its own Pinocchio ``Data`` (see :attr:`data`).

    Attributes:
        name: Robot name.
        tip: Name of the tip frame.
        model: The reduced Pinocchio model (only the chain's joints).
        nq: Number of joints on the chain.
        joint_names: Names of those joints, base first.
        lower: Lower position limits [rad] (or [m] for prismatic joints).
        upper: Upper position limits [rad].
        velocity_limit: Speed limits [rad/s].
        source: The URDF (and SRDF) the robot was loaded from, which its
            collision geometry is read from; ``None`` for a robot built from
            a Pinocchio model directly.
    """

    source: RobotSource | None = None

    def __init__(self, model: pin.Model, tip: str, *, name: str | None = None) -> None:
        """Wrap a Pinocchio model whose joints all move the tip frame.

        Args:
            model: Pinocchio model of a fixed-base serial chain.
            tip: Tip frame name.
            name: Robot name, the model's by default.

        Raises:
            FrameNotFound: ``tip`` is not a frame of ``model``.
            TipFrameError: ``tip`` is fixed to the world, or some joints do not move it.
            JointLimitError: A joint is continuous, multi-DOF or unlimited.
        """
        self._frame_id = tip_frame_id(model, tip)
        chain = set(model.supports[model.frames[self._frame_id].parentJoint])
        off_chain = [str(model.names[j]) for j in range(1, model.njoints) if j not in chain]
        if off_chain:
            raise TipFrameError(
                f"joints {off_chain} do not move frame {tip!r}: they are on another branch. "
                "Load the robot with Robot.from_urdf, which locks them, or pick a tip they move."
            )
        self.model = model
        self._local = threading.local()
        self.tip = tip
        self.name = name or model.name
        self.nq = model.nq
        self.joint_names = [str(n) for n in list(model.names)[1:]]
        self.lower = _read_only(model.lowerPositionLimit)
        self.upper = _read_only(model.upperPositionLimit)
        self.velocity_limit = _read_only(model.velocityLimit)
        self._check_joints()
        self.identity = self._identity()

    @property
    def data(self) -> pin.Data:
        """The calling thread's Pinocchio workspace (made on the thread's first use)."""
        try:
            return self._local.data
        except AttributeError:
            return self._new_data()

    def _new_data(self) -> pin.Data:
        data = self._local.data = self.model.createData()
        return data

    def pose_pass(self) -> PosePass:
        """The calling thread's pose pass: its own Data, views and step buffers (:class:`.PosePass`)."""
        try:
            pose: PosePass = self._local.pose
            return pose
        except AttributeError:
            pose = self._local.pose = PosePass(self.model, self._frame_id)
        return pose

    def __getstate__(self) -> dict[str, object]:
        """Pickle and deepcopy without the per-thread workspaces (they are remade on use)."""
        state = self.__dict__.copy()
        del state["_local"]
        return state

    def __setstate__(self, state: dict[str, object]) -> None:
        self.__dict__.update(state)
        self._local = threading.local()

    # -- construction ---------------------------------------------------------------
    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        tip: str,
        *,
        name: str | None = None,
        locked: Mapping[str, float] | None = None,
        srdf: str | Path | None = None,
    ) -> Robot:
        """Load the chain from the URDF's root to frame ``tip``.

        Args:
            path: URDF file.
            tip: Frame whose origin is the tool tip (a link or joint name).
            name: Robot name, the URDF's by default.
            locked: Positions of joints off the chain (default: their neutral
                position); they do not move the tip anyway.
            srdf: SRDF file whose ``disable_collisions`` the self-collision
                pairs leave out (:mod:`powercube_snac.robots.collision`).
                Meshes are looked up in the URDF's folder and its parents.

        Returns:
            The robot.

        Raises:
            URDFError: Missing or malformed file (URDF or SRDF).
            FrameNotFound: ``tip`` is not a frame (the message lists them).
            TipFrameError: No joint moves ``tip`` (it is fixed to the world).
            JointLimitError: A chain joint is continuous, multi-DOF or unlimited.
        """
        if not isinstance(path, (str, os.PathLike)):
            raise InvalidInputError(f"path must name a URDF file (str or pathlib.Path), got {path!r}")
        path = Path(path)
        xml = read_text(path)
        check_joint_tree(xml, str(path))
        try:
            model = pin.buildModelFromUrdf(str(path))
        except Exception as exc:  # Pinocchio raises bare RuntimeError/ValueError
            raise URDFError(str(path), f"Pinocchio could not parse it ({exc}); fix the XML") from exc
        srdf_xml = None if srdf is None else read_text(Path(srdf))
        folders = tuple(str(folder) for folder in path.resolve().parents)
        source = RobotSource(xml, tip, name or model.name, locked_items(locked), srdf_xml, folders)
        return cls._from_full_model(model, tip, name=name, locked=locked, source=source)

    @classmethod
    def from_urdf_string(
        cls,
        xml: str,
        tip: str,
        *,
        name: str | None = None,
        locked: Mapping[str, float] | None = None,
        srdf: str | None = None,
        package_dirs: tuple[str, ...] = (),
    ) -> Robot:
        """Like :meth:`from_urdf`, from the URDF text (``srdf``: SRDF text; meshes in ``package_dirs``)."""
        check_joint_tree(xml, "<string>")
        try:
            model = pin.buildModelFromXML(xml)
        except Exception as exc:
            raise URDFError("<string>", f"Pinocchio could not parse it ({exc}); fix the XML") from exc
        source = RobotSource(xml, tip, name or model.name, locked_items(locked), srdf, tuple(package_dirs))
        return cls._from_full_model(model, tip, name=name, locked=locked, source=source)

    @classmethod
    def _from_full_model(
        cls,
        model: pin.Model,
        tip: str,
        *,
        name: str | None,
        locked: Mapping[str, float] | None,
        source: RobotSource,
    ) -> Robot:
        to_lock, reference = chain_reduction(model, tip, locked)
        reduced = pin.buildReducedModel(model, to_lock, reference) if to_lock else model
        reduced.name = model.name
        robot = cls(reduced, tip, name=name)
        robot.source = source
        return robot

    def _check_joints(self) -> None:
        bad = [
            f"{n} ({j.shortname()})"
            for n, j in zip(self.joint_names, list(self.model.joints)[1:])
            if j.nq != 1 or j.nv != 1 or not j.shortname().startswith(_ONE_DOF_JOINTS)
        ]
        if bad:
            raise JointLimitError(
                bad,
                "only revolute and prismatic joints with position limits are supported "
                "on the chain; make continuous joints 'revolute' with <limit lower upper>, "
                "or lock them",
            )
        unlimited = [
            n
            for n, lo, hi in zip(self.joint_names, self.lower, self.upper)
            if not (
                math.isfinite(lo) and math.isfinite(hi) and -_LIMIT_MAGNITUDE < lo < hi < _LIMIT_MAGNITUDE
            )
        ]
        if unlimited:
            raise JointLimitError(
                unlimited, "need finite position limits lower < upper; add <limit lower upper> in the URDF"
            )

    def _identity(self) -> str:
        """Hash the chain's kinematics: limits and (x, J) at fixed configurations."""
        rng = np.random.default_rng(20240611)
        digest = hashlib.sha256(f"{self.nq}".encode())
        digest.update(np.round(np.concatenate([self.lower, self.upper]), 6).tobytes())
        for _ in range(8):
            q = rng.uniform(self.lower, self.upper)
            x, J = self.kinematics(q, check=False)
            digest.update(np.round(np.concatenate([x, J.ravel()]), 7).tobytes())
        return digest.hexdigest()[:16]

    # -- kinematics -----------------------------------------------------------------
    def check_configuration(self, q: object) -> np.ndarray:
        """``q`` as a finite ``(nq,)`` vector, its squared norm finite, or :class:`InvalidInputError`."""
        return as_vector(q, self.nq, "configuration q", finite_norm=True)

    def kinematics(self, q: object, *, check: bool = True) -> tuple[np.ndarray, np.ndarray]:
        """Tip position and positional Jacobian in one Pinocchio pass.

        This is the hot path every controller's ``step`` goes through.

        Args:
            q: Joint configuration, shape ``(nq,)`` [rad].
            check: Validate ``q`` first. Pass ``False`` only for a float
                vector of shape ``(nq,)`` that is already checked (a
                controller's ``step`` checks once, then calls this).

        Returns:
            ``(x, J)``: tip position in the world frame [m], shape ``(3,)``, and
            the world-aligned 3 x nq Jacobian of that point [m/rad].
        """
        if check:
            q = self.check_configuration(q)
        try:  # the property, inlined: this is the hot path
            data = self._local.data
        except AttributeError:
            data = self._new_data()
        model, frame_id = self.model, self._frame_id
        pin.computeJointJacobians(model, data, q)
        x = pin.updateFramePlacement(model, data, frame_id).translation.copy()
        J = pin.getFrameJacobian(model, data, frame_id, pin.LOCAL_WORLD_ALIGNED)[:3]
        return x, J

    def pose_kinematics(self, q: object, *, check: bool = True) -> tuple[pin.SE3, np.ndarray]:
        """Tip placement and its 6 x nq world-aligned Jacobian in one Pinocchio pass.

        Args:
            q: Joint configuration, shape ``(nq,)`` [rad].
            check: Validate ``q`` first (as in :meth:`kinematics`).

        Returns:
            ``(placement, J)``: the tip frame in the world (a ``pinocchio.SE3``
            the caller owns) and the Jacobian whose rows are the linear [m/rad]
            then angular [rad/rad] velocity of the tip frame in world axes
            (``pin.LOCAL_WORLD_ALIGNED``), a new array.
        """
        if check:
            q = self.check_configuration(q)
        data = self.data
        model, frame_id = self.model, self._frame_id
        pin.computeJointJacobians(model, data, q)
        placement = pin.SE3(pin.updateFramePlacement(model, data, frame_id))
        J = pin.getFrameJacobian(model, data, frame_id, pin.LOCAL_WORLD_ALIGNED).copy()
        return placement, J

    def position(self, q: object, *, check: bool = True) -> np.ndarray:
        """Tip position in the world frame [m] at configuration ``q`` [rad].

        ``check=False`` skips the validation of ``q`` (a checked float vector, as in
        :meth:`kinematics`).
        """
        if check:
            q = self.check_configuration(q)
        data = self.data
        pin.forwardKinematics(self.model, data, q)
        return pin.updateFramePlacement(self.model, data, self._frame_id).translation.copy()

    def positions(self, configurations: np.ndarray) -> np.ndarray:
        """Tip positions [m], shape ``(n, 3)``, of configurations of shape ``(n, nq)``."""
        Q = self.check_configurations(configurations)
        out = np.empty((len(Q), 3))
        self.pose_pass().positions_into(Q, out)
        return out

    def kinematics_batch(self, configurations: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`kinematics` for ``(n, nq)`` configurations: ``(n, 3)`` and ``(n, 3, nq)``."""
        Q = self.check_configurations(configurations)
        X, J = np.empty((len(Q), 3)), np.empty((len(Q), 3, self.nq))
        self.kinematics_into(Q, X, J)
        return X, J

    def kinematics_into(self, Q: np.ndarray, X: np.ndarray, J: np.ndarray) -> None:
        """:meth:`kinematics_batch` into given arrays, without input validation (hot path).

        Args:
            Q: Checked configurations, shape ``(n, nq)`` [rad].
            X: Output tip positions, shape ``(n, 3)`` [m].
            J: Output Jacobians, shape ``(n, 3, nq)`` [m/rad].
        """
        model, data, frame_id = self.model, self.data, self._frame_id
        world = pin.LOCAL_WORLD_ALIGNED
        for i, q in enumerate(Q):
            pin.computeJointJacobians(model, data, q)
            X[i] = pin.updateFramePlacement(model, data, frame_id).translation
            J[i] = pin.getFrameJacobian(model, data, frame_id, world)[:3]

    def pose_kinematics_into(self, Q: np.ndarray, P: np.ndarray, Rot: np.ndarray, J: np.ndarray) -> None:
        """:meth:`pose_kinematics` for ``(n, nq)`` configurations into given arrays (hot path, unchecked).

        Args:
            Q: Checked configurations, shape ``(n, nq)`` [rad].
            P: Output tip positions, shape ``(n, 3)`` [m].
            Rot: Output tip rotations (tip frame to world), shape ``(n, 3, 3)``.
            J: Output 6 x nq world-aligned Jacobians (linear rows, then
                angular), shape ``(n, 6, nq)``.
        """
        model, data, frame_id = self.model, self.data, self._frame_id
        world = pin.LOCAL_WORLD_ALIGNED
        for i, q in enumerate(Q):
            pin.computeJointJacobians(model, data, q)
            placement = pin.updateFramePlacement(model, data, frame_id)
            P[i], Rot[i] = placement.translation, placement.rotation
            J[i] = pin.getFrameJacobian(model, data, frame_id, world)

    def check_configurations(self, configurations: object) -> np.ndarray:
        """``configurations`` as a finite float array ``(n, nq)``, or :class:`InvalidInputError`."""
        Q = as_real_array(configurations, f"configurations must be an (n, {self.nq}) array", "configurations")
        if Q.ndim != 2 or Q.shape[1] != self.nq:
            raise InvalidInputError(f"configurations must have shape (n, {self.nq}), got {Q.shape}")
        if not np.isfinite(Q).all():
            raise InvalidInputError("configurations must be finite")
        return Q

    def solve_position(
        self, x_target: object, q_seed: object, *, tolerance: float = 1e-10, max_iterations: int = 200
    ) -> np.ndarray:
        """A configuration near ``q_seed`` whose tip is at ``x_target`` (Newton steps, for set-up).

        Damped minimum-norm Newton iterations, clipped to the joint limits.
        This sets up experiments (start configurations); it is not a controller.

        Raises:
            WorkspaceError: The target was not reached (unreachable, or the seed is poor).
        """
        target = as_vector(x_target, 3, "x_target")
        q = self.check_configuration(q_seed).copy()
        for _ in range(max_iterations):
            x, J = self.kinematics(q, check=False)
            error = target - x
            if float(np.linalg.norm(error)) < tolerance:
                return q
            step = J.T @ np.linalg.solve(J @ J.T + 1e-12 * np.eye(3), error)
            q = np.clip(q + step, self.lower, self.upper)
        raise WorkspaceError(
            f"could not place the tip of {self.name} at {target.tolist()} [m] from the given seed "
            f"(left {np.linalg.norm(target - self.position(q, check=False)):.2e} m away); the point is out "
            "of reach or the seed is poor, try another"
        )

    # -- sampling -------------------------------------------------------------------
    def sample_configurations(
        self,
        n: int,
        box_lower: object,
        box_upper: object,
        *,
        seed: int | np.random.Generator = 0,
        joint_lower: object | None = None,
        joint_upper: object | None = None,
        max_draws: int | None = None,
    ) -> np.ndarray:
        """Draw configurations uniformly in joint space whose tip lies in a box.

        Rejection sampling: joint vectors uniform in ``[joint_lower, joint_upper]``
        (the joint limits by default), kept when Pinocchio puts the tip inside
        ``[box_lower, box_upper]``.

        Args:
            n: Number of configurations.
            box_lower: Lower corner of the box [m].
            box_upper: Upper corner of the box [m].
            seed: Seed or generator; the same seed gives the same draws.
            joint_lower: Lower joint bounds of the draws [rad].
            joint_upper: Upper joint bounds of the draws [rad].
            max_draws: Give up after this many draws (default ``20000 * n + 10**6``).

        Returns:
            Array of shape ``(n, nq)``.

        Raises:
            WorkspaceError: Too few draws land in the box (it is outside, or on
                the edge of, the reachable workspace).
        """
        return sample_configurations(self, n, box_lower, box_upper, seed, joint_lower, joint_upper, max_draws)


def _read_only(values: np.ndarray) -> np.ndarray:
    array = np.array(values, dtype=float)
    array.setflags(write=False)
    return array
