"""The critics shipped with the package: ``ps.pretrained(name, robot=..., task=...)``.

Each shipped critic is one file under ``powercube_snac/data``, listed in
:data:`SHIPPED` by the robot it was trained for (its name: ``"powercube"`` or
an :data:`~powercube_snac.robots.EXAMPLE_ROBOTS` name), its task and its name
(the cost's, or a variant of it); the file's own robot identity is checked on
load, so a robot of the same name with another chain is refused.
"""

from __future__ import annotations

from importlib import resources
from pathlib import Path
from typing import Any

from ..exceptions import InvalidInputError, UnknownNameError
from ..robots.powercube import powercube
from ..robots.robot import Robot
from ..tasks import Task, as_task
from .snac import SNAC

#: Shipped critics: (robot name, task name, name) -> (file in ``powercube_snac/data``, controller options).
#: The joint-limit critic tracks any path in the cube only with the overshoot guard (docs/tracking.md,
#: "Tracking any path"); ``joint-limit-paper`` is the same critic without it, as the paper runs it.
SHIPPED: dict[tuple[str, str, str], tuple[str, dict[str, Any]]] = {
    ("powercube", "position", "quadratic"): ("quadratic.npz", {}),
    ("powercube", "position", "joint-limit"): ("joint-limit.npz", {"overshoot_guard": True}),
    ("powercube", "position", "joint-limit-paper"): ("joint-limit.npz", {}),
    # The pose task's fitted rpc critics (powercube_snac.critic_rpc), one per arm and cost, each
    # fitted in the box compare --task pose uses for the arm (the paper's cube; workspace_box(seed=0)).
    ("powercube", "pose", "quadratic"): ("pose-quadratic.npz", {}),
    ("powercube", "pose", "joint-limit"): ("pose-joint-limit.npz", {}),
    ("panda", "pose", "quadratic"): ("panda-pose-quadratic.npz", {}),
    ("panda", "pose", "joint-limit"): ("panda-pose-joint-limit.npz", {}),
    ("xarm7", "pose", "quadratic"): ("xarm7-pose-quadratic.npz", {}),
    ("xarm7", "pose", "joint-limit"): ("xarm7-pose-joint-limit.npz", {}),
}

#: The names shipped for the PowerCube's position task (the paper's), in order.
PRETRAINED: tuple[str, ...] = tuple(n for r, t, n in SHIPPED if (r, t) == ("powercube", "position"))


def _entry(name: object, robot_name: str, task: Task) -> tuple[str, dict[str, Any]]:
    if not isinstance(name, str):  # a list or dict would not even hash
        raise UnknownNameError(
            "pretrained critic", repr(name), [n for r, t, n in SHIPPED if (r, t) == (robot_name, task.name)]
        )
    key = (robot_name, task.name, name)
    if key not in SHIPPED:
        names = [n for r, t, n in SHIPPED if (r, t) == key[:2]]
        if names:
            raise UnknownNameError("pretrained critic", name, names)
        pairs = sorted({f"{r}/{t}" for r, t, _ in SHIPPED})
        raise UnknownNameError("robot/task with pretrained critics", f"{robot_name}/{task.name}", pairs)
    return SHIPPED[key]


def pretrained_path(name: str, robot_name: str = "powercube", task: str | Task = "position") -> Path:
    """Path of a shipped critic.

    Raises:
        UnknownNameError: Nothing of that name is shipped for that robot and task (the message lists what is).
    """
    file, _ = _entry(name, robot_name, as_task(task))
    return Path(str(resources.files("powercube_snac") / "data" / file))


def shipped_for(robot: Robot, task: str | Task = "position") -> list[str]:
    """The names of the critics shipped for ``robot`` (by its name) and ``task``."""
    checked = as_task(task)
    return [name for r, t, name in SHIPPED if (r, t) == (robot.name, checked.name)]


def pretrained(
    name: str, robot: Robot | None = None, *, task: str | Task = "position", kernel: str = "auto"
) -> SNAC:
    """A shipped SNAC, trained with the paper's budget.

    Args:
        name: For the PowerCube's position task: ``"quadratic"`` (R = I, K = 0.5),
            ``"joint-limit"`` (R(theta) of eq. 16 with theta_4 in (-1.25, 1.25), K = 0.1,
            with the overshoot guard that makes it track any path in the cube), or
            ``"joint-limit-paper"`` (the same critic without the guard, as the paper
            runs it). :data:`SHIPPED` lists every robot and task.
        robot: The robot to attach, which names the critic (the PowerCube, built if omitted).
        task: The critic's task (``"position"``, the default, or ``"pose"``: the
            fitted rpc critics of the PowerCube, the Panda and the xArm7, robots
            named by their ``EXAMPLE_ROBOTS`` names, ``"quadratic"`` or ``"joint-limit"``).
        kernel: Backend of the step (see :class:`SNAC`).

    Raises:
        UnknownNameError: Nothing of that name is shipped for the robot and task.
        RobotMismatchError: ``robot`` has the shipped critic's name but another chain.

    Regenerate the files with ``python -m powercube_snac.training --cost NAME --out ...``
    (``--task pose``, ``--robot ARM`` for the pose critics; see
    :mod:`powercube_snac.commands.train`); they are rebuilt bit for bit.
    """
    robot = robot if robot is not None else powercube()
    if not isinstance(robot, Robot):
        raise InvalidInputError(f"robot must be a powercube_snac.Robot, got {type(robot).__name__}")
    checked = as_task(task)
    _, options = _entry(name, robot.name, checked)
    return SNAC.load(
        pretrained_path(name, robot.name, checked), robot, kernel=kernel, task=checked, **options
    )
