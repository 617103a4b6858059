"""A box of tip targets inside an arm's reachable workspace, found by sampling.

The paper trains and tests the PowerCube in a 0.5 x 0.5 x 0.3 m cube centred
0.5 m from the shoulder of a 0.96 m arm (SPEC section 3). For another arm,
:func:`workspace_box` picks a box of the same proportions of *its* reach:

1. Draw configurations uniformly between the joint bounds and let Pinocchio
   give each tip position x and Jacobian J (:meth:`Robot.kinematics_batch`).
2. Find the base axis (the first revolute joint's, at mid-range), the
   shoulder (the point of that axis nearest the second revolute axis) and the
   reach L (the farthest sampled tip from the shoulder).
3. The box has the paper's extents relative to the reach, (0.52, 0.52, 0.31) L
   along the world's x, y, z. Candidates are all boxes on a lattice of a sixth
   of that size, scored by voxel counts (prefix sums, so every candidate is
   counted at once).
4. A candidate is admissible when all of it lies between 0.2 L and 0.9 L from
   the shoulder and at least 0.2 L from the base axis (the paper's cube: 0.22 L,
   0.87 L and 0.21 L), above ``floor`` (the paper's cube stands on z = 0), when
   at least ``min_share`` of the draws put the tip inside it (the paper's cube:
   0.6 %; starts are drawn by rejection), and when each of its 27 sub-boxes
   holds at least a tenth of its even share of those draws (no part of it only
   at the edge of reach).
5. Among admissible candidates the best conditioned wins: the largest mean
   inverse condition number sigma_min / sigma_max of J over the draws inside
   (the paper's cube is among the best conditioned places of the PowerCube).
   Candidates within 5 % of the best are equivalent; of those, the one whose
   centre lies nearest the ray from the shoulder along the world's +x axis
   (the front of a URDF robot, REP 103) is taken.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInputError, WorkspaceError
from ..validation import as_box, as_count, as_joint_range
from .robot import Robot

#: Extents of the paper's cube over the PowerCube's reach (0.3815 + 0.3085 + 0.2656 m).
BOX_SHAPE = np.array([0.5, 0.5, 0.3]) / 0.9556
#: Admissible distances from the shoulder and the base axis, in units of the reach.
NEAREST, FARTHEST, AXIS_CLEARANCE = 0.2, 0.9, 0.2
#: Lattice steps per box edge, and sub-boxes per edge for the coverage test.
_STEPS, _CELLS = 6, 3
#: Candidates whose conditioning is within this share of the best one are equivalent.
_TOLERANCE = 0.05


@dataclass(frozen=True)
class Reach:
    """Where an arm starts and how far it reaches.

    Attributes:
        shoulder: Shoulder point in the world frame [m].
        axis_point: A point of the base axis [m].
        axis: Unit direction of the base axis.
        reach: Largest sampled distance of the tip from the shoulder [m].
    """

    shoulder: np.ndarray
    axis_point: np.ndarray
    axis: np.ndarray
    reach: float


@dataclass(frozen=True)
class BoxSurvey:
    """How well a box of tip positions suits training and experiments.

    Attributes:
        lower: Lower corner [m].
        upper: Upper corner [m].
        share: Share of uniform joint draws whose tip lies in the box.
        conditioning: Mean sigma_min / sigma_max of J over those draws.
        coverage: Draws in the emptiest of the 27 sub-boxes over the even share (1 = even).
        draws: Joint configurations drawn.
    """

    lower: np.ndarray
    upper: np.ndarray
    share: float
    conditioning: float
    coverage: float
    draws: int


def sample_workspace(
    robot: Robot,
    samples: int,
    *,
    seed: int | np.random.Generator = 0,
    joint_lower: object | None = None,
    joint_upper: object | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Tip positions [m] and inverse condition numbers of J of uniform joint draws.

    Returns:
        ``(X, c)`` of shapes ``(samples, 3)`` and ``(samples,)``.
    """
    samples = as_count(samples, "samples")
    q_lo, q_hi = as_joint_range(joint_lower, joint_upper, (robot.lower, robot.upper))
    rng = seed if isinstance(seed, np.random.Generator) else np.random.default_rng(seed)
    X, J = robot.kinematics_batch(rng.uniform(q_lo, q_hi, size=(int(samples), robot.nq)))
    eigenvalues = np.linalg.eigvalsh(J @ J.transpose(0, 2, 1))  # ascending, sigma^2
    return X, np.sqrt(np.maximum(eigenvalues[:, 0], 0.0) / np.maximum(eigenvalues[:, -1], 1e-300))


def arm_reach(robot: Robot, X: np.ndarray) -> Reach:
    """Base axis and shoulder (from the joint axes at mid-range) and the reach of tips ``X``."""
    model, data = robot.model, robot.data
    J = pin.computeJointJacobians(model, data, (robot.lower + robot.upper) / 2.0)
    axes = []
    for column in J.T:  # world-frame twist (v, w) of each joint's unit motion
        v, w = column[:3], column[3:]
        if np.linalg.norm(w) > 0.5:  # revolute: w is the unit axis, w x v / |w|^2 a point on it
            axes.append((np.cross(w, v), w / np.linalg.norm(w)))
    if not axes:  # only prismatic joints: no base axis to keep away from
        shoulder = np.asarray(data.oMi[1].translation, dtype=float).copy()
        return Reach(shoulder, shoulder, np.zeros(3), _reach(X, shoulder))
    point, axis = axes[0]
    shoulder = point if len(axes) == 1 else _nearest_on_line(point, axis, *axes[1])
    return Reach(shoulder, point, axis, _reach(X, shoulder))


def survey_box(
    robot: Robot,
    lower: object,
    upper: object,
    *,
    samples: int = 200_000,
    seed: int = 0,
    joint_lower: object | None = None,
    joint_upper: object | None = None,
) -> BoxSurvey:
    """Measure a box: share of draws inside, conditioning and coverage (see :class:`BoxSurvey`)."""
    lo, hi = as_box(lower, upper)
    X, c = sample_workspace(robot, samples, seed=seed, joint_lower=joint_lower, joint_upper=joint_upper)
    inside = np.all((lo <= X) & (hi >= X), axis=1)
    count = int(inside.sum())
    cell = np.minimum(((X[inside] - lo) / (hi - lo) * _CELLS).astype(int), _CELLS - 1)
    per_cell = np.bincount(cell @ np.array([_CELLS**2, _CELLS, 1]), minlength=_CELLS**3)
    return BoxSurvey(
        lower=lo,
        upper=hi,
        share=count / len(X),
        conditioning=float(c[inside].mean()) if count else 0.0,
        coverage=float(per_cell.min() * _CELLS**3 / count) if count else 0.0,
        draws=len(X),
    )


def check_box(
    robot: Robot,
    lower: object,
    upper: object,
    *,
    samples: int = 200_000,
    seed: int = 0,
    joint_lower: object | None = None,
    joint_upper: object | None = None,
) -> BoxSurvey:
    """Survey a box and refuse it if it is (partly) out of reach.

    Raises:
        WorkspaceError: Fewer than 100 of the draws put the tip in the box, or
            one of its 27 sub-boxes got none.
    """
    survey = survey_box(
        robot, lower, upper, samples=samples, seed=seed, joint_lower=joint_lower, joint_upper=joint_upper
    )
    box = f"{survey.lower.tolist()} .. {survey.upper.tolist()} [m]"
    hint = "Move or shrink it, or let powercube_snac.workspace.workspace_box(robot) choose one."
    inside = round(survey.share * survey.draws)
    if inside < 100:
        raise WorkspaceError(
            f"only {inside} of {survey.draws} random configurations of {robot.name} put the tip in the "
            f"box {box}: it is outside or at the edge of the reachable workspace. {hint}"
        )
    if survey.coverage == 0.0:
        raise WorkspaceError(
            f"part of the box {box} is outside the reachable workspace of {robot.name}: one of its "
            f"27 sub-boxes got none of {inside} configurations that reach the box. {hint}"
        )
    return survey


def workspace_box(
    robot: Robot,
    *,
    seed: int = 0,
    samples: int = 100_000,
    floor: float | None = 0.0,
    min_share: float = 0.005,
    joint_lower: object | None = None,
    joint_upper: object | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """A box of the paper's proportions inside the arm's reachable workspace (module docstring).

    Args:
        robot: The robot.
        seed: Seed of the joint draws; the same seed gives the same box.
        samples: Uniform joint draws.
        floor: Lowest z of the box in the world frame [m] (``None``: no floor).
        min_share: Least share of draws that must put the tip in the box.
        joint_lower: Lower joint bounds of the draws (the robot's limits by default) [rad].
        joint_upper: Upper joint bounds of the draws [rad].

    Returns:
        ``(lower, upper)`` corners [m].

    Raises:
        WorkspaceError: No candidate is admissible (e.g. the floor is above the reach).
    """
    if not 0.0 < min_share < 1.0:
        raise InvalidInputError(f"min_share must be in (0, 1), got {min_share}")
    X, c = sample_workspace(robot, samples, seed=seed, joint_lower=joint_lower, joint_upper=joint_upper)
    reach = arm_reach(robot, X)
    size = BOX_SHAPE * reach.reach
    step = size / _STEPS
    origin = reach.shoulder - (np.ceil(reach.reach / step) + _STEPS) * step
    index = np.floor((X - origin) / step).astype(int)
    shape = index.max(axis=0) + 1
    counts = _prefix(np.bincount(np.ravel_multi_index(index.T, shape), minlength=np.prod(shape)), shape)
    sums = _prefix(np.bincount(np.ravel_multi_index(index.T, shape), c, minlength=np.prod(shape)), shape)
    corners = np.stack(np.meshgrid(*(np.arange(n - _STEPS + 1) for n in shape), indexing="ij"), -1)
    corners = corners.reshape(-1, 3)
    inside = _block(counts, corners, _STEPS)
    cell = _STEPS // _CELLS
    per_cell = np.stack(
        [_block(counts, corners + cell * np.array(o), cell) for o in np.ndindex(_CELLS, _CELLS, _CELLS)]
    )
    lower = origin + corners * step
    centre = lower + size / 2.0
    ok = (inside >= min_share * len(X)) & (per_cell.min(axis=0) * _CELLS**3 >= 0.1 * inside)
    ok &= _geometry_admissible(lower, size, reach)
    if floor is not None:
        ok &= lower[:, 2] >= floor - 1e-12
    if not ok.any():
        raise WorkspaceError(
            f"no box of {np.round(size, 3).tolist()} m lies inside the reachable workspace of {robot.name} "
            f"(reach {reach.reach:.3f} m from the shoulder {np.round(reach.shoulder, 3).tolist()}) with "
            f"at least {100 * min_share:.1f} % of random configurations in it"
            + (f" above z = {floor} m; lower the floor or pass floor=None" if floor is not None else "")
            + "; or pass a box yourself"
        )
    conditioning = np.where(ok, _block(sums, corners, _STEPS) / np.maximum(inside, 1), -np.inf)
    equivalent = np.flatnonzero(conditioning >= (1.0 - _TOLERANCE) * conditioning.max())
    direction = centre[equivalent] - reach.shoulder
    angle = np.arccos(np.clip(direction[:, 0] / np.linalg.norm(direction, axis=1), -1.0, 1.0))
    best = equivalent[np.lexsort((-conditioning[equivalent], np.round(angle, 9)))[0]]
    # Millimetres are plenty, and keep reports readable.
    return np.round(lower[best], 3), np.round(lower[best] + size, 3)


def _nearest_on_line(
    point: np.ndarray, axis: np.ndarray, other_point: np.ndarray, other_axis: np.ndarray
) -> np.ndarray:
    """The point of line (point, axis) nearest line (other_point, other_axis)."""
    w = point - other_point
    b = float(axis @ other_axis)
    if 1.0 - b * b < 1e-9:  # parallel: project the other line's point
        return point - (w @ axis) * axis
    t = (b * (other_axis @ w) - axis @ w) / (1.0 - b * b)
    return point + t * axis


def _reach(X: np.ndarray, shoulder: np.ndarray) -> float:
    return float(np.linalg.norm(X - shoulder, axis=1).max())


def _prefix(values: np.ndarray, shape: np.ndarray) -> np.ndarray:
    """3-D prefix sums with a zero border: ``P[i, j, k]`` sums voxels below (i, j, k)."""
    P = np.zeros(tuple(shape + 1))
    P[1:, 1:, 1:] = values.reshape(tuple(shape)).cumsum(0).cumsum(1).cumsum(2)
    return P


def _block(P: np.ndarray, start: np.ndarray, n: int) -> np.ndarray:
    """Sums over the n x n x n voxel blocks starting at ``start`` (rows of indices)."""
    i, j, k = start.T
    a, b, c = i + n, j + n, k + n
    return (
        P[a, b, c] - P[i, b, c] - P[a, j, c] - P[a, b, k] + P[i, j, c] + P[i, b, k] + P[a, j, k] - P[i, j, k]
    )


def _geometry_admissible(lower: np.ndarray, size: np.ndarray, reach: Reach) -> np.ndarray:
    """Boxes between NEAREST and FARTHEST reach from the shoulder, AXIS_CLEARANCE from the base axis."""
    L = reach.reach
    nearest = np.linalg.norm(np.clip(reach.shoulder, lower, lower + size) - reach.shoulder, axis=1)
    far_corner = np.abs(lower + size / 2.0 - reach.shoulder) + size / 2.0
    ok = (nearest >= NEAREST * L) & (np.linalg.norm(far_corner, axis=1) <= FARTHEST * L)
    if not np.any(reach.axis):
        return ok
    # Distance of a 5 x 5 x 5 grid of each box's points from the base axis.
    grid = np.stack(np.meshgrid(*[np.linspace(0.0, 1.0, 5)] * 3, indexing="ij"), -1).reshape(-1, 3) * size
    clearance = np.full(len(lower), np.inf)
    for offset in grid:
        v = lower + offset - reach.axis_point
        distance = np.linalg.norm(v - np.outer(v @ reach.axis, reach.axis), axis=1)
        clearance = np.minimum(clearance, distance)
    return ok & (clearance >= AXIS_CLEARANCE * L)
