"""The benchmark's grid: the arms, what each runs (and why not), the settings of the runs.

An :class:`Arm` is a robot and the setup its runs take place in: the paper's cube
and costs for the PowerCube, a box of the same proportions of its reach
(:func:`~powercube_snac.robots.workspace_box`, seed 0, as ``compare`` places another
arm) for any other. A task runs on an arm where the arm is redundant for it (more
joints than the task's dimensions); elsewhere the grid says why it does not.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from ..exceptions import InvalidInputError, UnknownNameError
from ..experiments import Setup, paper_setup
from ..robots.examples import EXAMPLE_ROBOTS, example_robot
from ..robots.powercube import powercube
from ..robots.robot import Robot
from ..robots.workspace import workspace_box
from ..tasks import Task

#: The paper's arm, by its name in ``--robots``.
POWERCUBE = "powercube"
#: Every arm the package ships, in table order: the PowerCube, then the example-robot-data arms.
ARMS: tuple[str, ...] = (POWERCUBE, *EXAMPLE_ROBOTS)
#: Targets drawn per block (each block seeded by its index): target i's start and target are
#: the same whatever the number of targets asked for, the block size of a job or the workers.
BLOCK = 50
#: Seed of the tuning set (disjoint from the reported runs' draws, as ``compare``'s tuning).
TUNING_SEED = 1000


@dataclass(frozen=True)
class Settings:
    """What the benchmark runs with.

    Attributes:
        targets: Seeded random reachable targets per arm, task and cost (each from its own start).
        steps: The horizon: a run that is not within the task's tolerances after it fails.
        seed: Seed of every start and target (block ``b`` draws from ``[seed, b, ...]``).
        optimal_targets: The first targets of each arm, task and cost whose runs take the whole
            horizon and get the optimum of their integral cost (the subsample of cost / optimum).
        tuning_runs: Runs of the tuning set (seed :data:`TUNING_SEED`) each grid point is scored on.
        train_targets: Training targets of a critic trained where none is shipped.
        train_seed: Seed of that training.
    """

    targets: int = 50
    steps: int = 150
    seed: int = 0
    optimal_targets: int = 5
    tuning_runs: int = 3
    train_targets: int = 5000
    train_seed: int = 0

    def __post_init__(self) -> None:
        """Check the sizes.

        Raises:
            InvalidInputError: A size that is not a positive integer (or a negative seed or subsample).
        """
        for name in ("targets", "steps", "tuning_runs", "train_targets"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise InvalidInputError(f"{name} must be a positive integer, got {value!r}")
        for name in ("seed", "optimal_targets", "train_seed"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise InvalidInputError(f"{name} must be an integer >= 0, got {value!r}")
        if self.steps < 2:
            raise InvalidInputError(f"steps must be at least 2 (the optimum's horizon), got {self.steps}")

    @property
    def optimal_runs(self) -> int:
        """Targets of the optimum's subsample (no more than the targets)."""
        return min(self.optimal_targets, self.targets)


@dataclass(frozen=True)
class Arm:
    """One arm of the grid and where its runs take place.

    Attributes:
        name: Its name in the tables (``--robots`` name, or the URDF's robot name).
        robot: The robot.
        setup: Box of starts, targets and critic zones, and the costs' parameters.
        notes: What the tables need said about the arm (prismatic joints, ...).
    """

    name: str
    robot: Robot
    setup: Setup
    notes: tuple[str, ...] = ()

    def not_redundant(self, task: Task) -> str | None:
        """Why the arm does not run ``task`` (not redundant for it), or ``None`` if it does."""
        nq, m = self.robot.nq, task.dim
        if nq > m:
            return None
        reach = "no joint left to resolve" if nq == m else f"fewer joints than its {m} dimensions"
        return (
            f"{self.name} has {nq} joints, the {m}-D {task.name} task {reach}: not redundant, nothing "
            "for a redundancy resolution to choose"
        )

    def to_json(self) -> dict[str, object]:
        """Name, joints, box and notes."""
        lower, upper = self.setup.box
        return {
            "name": self.name,
            "joints": self.robot.nq,
            "joint_names": list(self.robot.joint_names),
            "identity": self.robot.identity,
            "box": [lower.tolist(), upper.tolist()],
            "notes": list(self.notes),
        }


def prismatic_joints(robot: Robot) -> list[str]:
    """Names of the robot's prismatic joints (Pinocchio's ``JointModelP*``)."""
    return [
        name
        for name, joint in zip(robot.joint_names, list(robot.model.joints)[1:])
        if joint.shortname().startswith("JointModelP")
    ]


def make_arm(robot: Robot, *, paper: bool = False) -> Arm:
    """The arm of ``robot``: the paper's setup if ``paper``, else one fitted to its workspace."""
    setup = paper_setup() if paper else Setup.fitted(*workspace_box(robot, seed=0))
    notes = []
    prismatic = prismatic_joints(robot)
    if prismatic:
        notes.append(
            f"prismatic joint(s) {', '.join(prismatic)} [m]: every controller runs, but step norms, the "
            "integral cost's R and the joint-limit cost's gradient add metres to radians"
        )
    return Arm(robot.name, robot, setup, tuple(notes))


def load_arms(names: Sequence[str], urdf: tuple[Path, str] | None = None) -> list[Arm]:
    """The arms ``names`` (of :data:`ARMS`), then the ``urdf`` chain ``(path, tip frame)`` if given.

    Raises:
        UnknownNameError: A name not in :data:`ARMS`.
        InvalidInputError: An arm named twice.
    """
    unknown = [name for name in names if name not in ARMS]
    if unknown:
        raise UnknownNameError("benchmark robot", unknown[0], ARMS)
    if len(set(names)) != len(names):
        raise InvalidInputError(f"--robots names an arm twice: {list(names)}")
    arms = [
        make_arm(powercube(), paper=True) if n == POWERCUBE else make_arm(example_robot(n)) for n in names
    ]
    if urdf is not None:
        arm = make_arm(Robot.from_urdf(urdf[0], tip=urdf[1]))
        if arm.name in names:
            raise InvalidInputError(f"the --urdf robot is named {arm.name!r} like a --robots arm; rename one")
        arms.append(arm)
    return arms
