"""How a closed-loop positioning run ended, so that a user can tell "unreachable" from "slow".

:func:`run_status` reads a finished run (a :class:`~.records.Trajectory`) with
the joint bounds it ran under and the arm's reach (:func:`arm_reach_of`):

* ``reached``: the last error is below the accuracy (0.1 mm by default);
* ``out of reach``: the target is farther from the shoulder than the arm reaches;
* ``still converging``: the error fell by more than ``min_progress`` of itself
  over the last ``window`` steps: more steps would get closer;
* ``stuck at a limit``: no progress, and a joint within ``limit_share`` of its
  range of a bound is where the error's gradient ``J^T e`` would push it
  further: the bound is what stops the run;
* ``stalled``: no progress with nothing of the above to blame (a singularity
  or a local minimum of the controller);
* ``failed``: the controller raised an error and the run stopped early.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .. import paper
from ..robots.robot import Robot
from ..robots.workspace import Reach, arm_reach, sample_workspace
from .records import Trajectory


class RunStatus(str, enum.Enum):
    """How a run ended (the value is the name reports print)."""

    REACHED = "reached"
    CONVERGING = "still converging"
    AT_LIMIT = "stuck at a limit"
    OUT_OF_REACH = "out of reach"
    STALLED = "stalled"
    FAILED = "failed"


@dataclass(frozen=True)
class StatusReport:
    """A run's status and the numbers it was read from.

    Attributes:
        status: How the run ended.
        final_error: ``||e||`` at the last step [m].
        progress: Share of the error removed over the last ``window`` steps.
        target_distance: Distance of the (last) target from the shoulder [m].
        reach: The arm's reach from the shoulder [m].
        blocking_joints: Indices of the joints a bound holds back (``stuck at a limit``).
    """

    status: RunStatus
    final_error: float
    progress: float
    target_distance: float
    reach: float
    blocking_joints: tuple[int, ...] = ()


@lru_cache(maxsize=16)
def arm_reach_of(robot: Robot, samples: int = 20_000, seed: int = 0) -> Reach:
    """Shoulder and reach of ``robot`` from ``samples`` seeded joint draws (cached per robot)."""
    X, _ = sample_workspace(robot, samples, seed=seed)
    return arm_reach(robot, X)


def run_status(
    trajectory: Trajectory,
    robot: Robot,
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    reach: Reach | None = None,
    tolerance: float = paper.ACCURACY,
    window: int = 10,
    min_progress: float = 0.01,
    limit_share: float = 0.02,
) -> StatusReport:
    """Classify a finished run (see the module docstring for the rules, applied in that order).

    Args:
        trajectory: The run; its last ``x_d`` row is the target it ended on.
        robot: The robot it ran on.
        lower: Joint bounds it ran under (the cost's, else the robot's) [rad].
        upper: Upper joint bounds [rad].
        reach: The arm's reach (default :func:`arm_reach_of`).
        tolerance: Accuracy that counts as reached [m].
        window: Steps over which progress is measured.
        min_progress: Share of the error that must go in ``window`` steps to be converging.
        limit_share: A joint this share of its range from a bound is at it.
    """
    reach = arm_reach_of(robot) if reach is None else reach
    errors = trajectory.error_norm
    final = float(errors[-1])
    target = trajectory.x_d[-1]
    distance = float(np.linalg.norm(target - reach.shoulder))
    # Progress only since the target last changed (a jump mid-run starts afresh).
    same = np.all(trajectory.x_d == target, axis=1)
    since = len(same) - int(np.argmin(same[::-1])) if not same.all() else 0
    recent = errors[max(since, len(errors) - 1 - window) :]
    progress = float((recent[0] - recent[-1]) / recent[0]) if recent[0] > 0.0 else 0.0

    def report(status: RunStatus, blocking: tuple[int, ...] = ()) -> StatusReport:
        return StatusReport(status, final, progress, distance, float(reach.reach), blocking)

    if trajectory.failure is not None:
        return report(RunStatus.FAILED)
    if final < tolerance:
        return report(RunStatus.REACHED)
    if distance > reach.reach:
        return report(RunStatus.OUT_OF_REACH)
    if progress > min_progress:
        return report(RunStatus.CONVERGING)
    q = trajectory.q[-1]
    _, J = robot.kinematics(q)
    push = J.T @ (target - trajectory.x[-1])  # where the error would move the joints
    margin = limit_share * (np.asarray(upper) - np.asarray(lower))
    blocked = ((q - lower < margin) & (push < 0.0)) | ((upper - q < margin) & (push > 0.0))
    if blocked.any():
        return report(RunStatus.AT_LIMIT, tuple(int(i) for i in np.flatnonzero(blocked)))
    return report(RunStatus.STALLED)
