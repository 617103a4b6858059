"""The pose task's training space: reachable placements of the run's start pool as targets.

The goal of an episode is a 4 x 4 homogeneous transform; ``x_d`` depends on the
orientation reached (``[p_d, l log3(R_d R^T)]``), so it is recomputed at every
step. Targets are the tool placements of the run's random start configurations
(drawn once, inside the box and the cost's joint bounds, hence reachable) whose
tip lies in the ball; each episode pairs one with an independently drawn start.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .space import TrainingSpace

if TYPE_CHECKING:
    from ..robots.robot import Robot
    from .task import Task


class PoseSpace(TrainingSpace):
    """Position and orientation of the tool frame; goals are 4 x 4 homogeneous transforms."""

    goal_shape = (4, 4)
    #: The update grows with ||K e||^2, and orientation errors of random reachable
    #: targets reach pi rad (pi m at l = 1 m) against the cube's < 0.6 m: the default
    #: 0.2 / K^2 diverges (PowerCube, 3000 targets); of 0.02, 0.1, 0.2 and 0.4 (K = 0.5)
    #: 0.1 left the lowest held-out residual, hence 1/8.
    learning_rate_scale = 0.125
    #: With one degree of redundancy the pose leaves a joint few ways around a
    #: bound. Unclipped, joint-limit training episodes end more and more steps
    #: at a bound (38 % at 30 000 targets, 59 % at 50 000 on the PowerCube),
    #: where the arm stalls; then lambda_d = e + lambda_hat(e) is met best by
    #: ever larger weights (the median zone weight x 11 between 30 000 and
    #: 50 000 targets, the relative residual down to 0.05), and the critic's
    #: closed loop runs away: its held-out episodes end farther from their
    #: targets than they start (training seeds 0, 1, 2; docs/pose.md, "Pose
    #: tasks"). Clipped as the controller is, none ran away.
    safeguard = True

    def __init__(self, task: Task, robot: Robot) -> None:
        """Bind the task to the robot; :meth:`prepare` gives the target configurations."""
        super().__init__(task, robot)
        self.length = float(task.params()["length"])  # type: ignore[arg-type]
        self._pool_goals = np.empty((0, 4, 4))
        self._pool_tips = np.empty((0, 3))

    def prepare(self, pool: np.ndarray) -> None:
        """The placements of the start configurations ``pool`` are the targets."""
        self._pool_goals = self.current_goals(pool)
        self._pool_tips = self._pool_goals[:, :3, 3].copy()

    def ball_targets(
        self,
        rng: np.random.Generator,
        n: int,
        lower: np.ndarray,
        upper: np.ndarray,
        centre: np.ndarray,
        radius: float,
    ) -> np.ndarray:
        """``n`` placements drawn (with repetition) from those whose tip lies in the ball.

        The pool's tips are all in the box; if none is in the ball (a tiny pool),
        the one nearest the centre serves.
        """
        distance = np.linalg.norm(self._pool_tips - centre, axis=1)
        inside = np.flatnonzero(distance < radius)
        if not inside.size:
            inside = np.array([int(np.argmin(distance))])
        return self._pool_goals[inside[rng.integers(0, len(inside), size=n)]]

    def held_out_targets(
        self,
        rng: np.random.Generator,
        n: int,
        lower: np.ndarray,
        upper: np.ndarray,
        joint_lower: np.ndarray,
        joint_upper: np.ndarray,
    ) -> np.ndarray:
        """Placements of configurations in the box and the joint bounds."""
        Q = self.robot.sample_configurations(
            n, lower, upper, seed=rng, joint_lower=joint_lower, joint_upper=joint_upper
        )
        return self.current_goals(Q)

    def kinematics_into(self, Q: np.ndarray, goals: np.ndarray, X: np.ndarray, J: np.ndarray) -> np.ndarray:
        """:meth:`PoseTask.kinematics <powercube_snac.tasks.PoseTask.kinematics>` for a batch, bit for bit.

        One Pinocchio pass per row (``Robot.pose_pass``) and one
        ``kernel.pose_inputs_from_data`` call writing the row: ``x = [p, 0]``,
        ``J = [J_v; l J_w]`` and ``x_d = [p_d, l log3(R_d R^T)]``.
        """
        X_d = np.empty_like(X)
        self.robot.pose_pass().inputs_into(Q, goals, self.length, self.kernel, X, J, X_d)
        return X_d

    def current_goals(self, Q: np.ndarray) -> np.ndarray:
        """The tool placements as 4 x 4 transforms (``Robot.pose_kinematics``'s, bit for bit)."""
        H = np.empty((len(Q), 4, 4))
        self.robot.pose_pass().placements_into(np.asarray(Q, dtype=float), H)
        return H
