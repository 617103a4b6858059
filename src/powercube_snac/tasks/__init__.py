"""What the tool must do: reach a position (3-D, the paper's task) or a pose (6-D), or a task of yours.

One task per module, each a :class:`Task` that answers every question generic
code asks of it (its targets and their check, ``(x, J, x_d)``, its error
measures, metrics and report columns, the optimum's residual, its training
space). The registry :data:`TASKS` names them; adding a task is one module and
one line here (``tests/test_task_extension.py`` adds a 5-D one from the test file).

>>> from powercube_snac.tasks import make_task
>>> make_task("pose", length=0.5).dim
6
"""

from __future__ import annotations

from ..exceptions import InvalidInputError, UnknownNameError
from .pose import ORIENTATION, ROTATION_TOLERANCE, PoseTask, pose_targets
from .pose_space import PoseSpace
from .position import PositionSpace, PositionTask
from .space import TrainingSpace
from .task import POSITION, ErrorMeasure, ErrorRecord, Stepper, Task

#: The tasks by name, the default first.
TASKS: dict[str, type[Task]] = {PositionTask.name: PositionTask, PoseTask.name: PoseTask}


def available_tasks() -> list[str]:
    """Names of the registered tasks (all of them run here: none has an optional dependency)."""
    return list(TASKS)


def make_task(name: str = "position", **params: object) -> Task:
    """The task registered as ``name``, built with ``params``.

    Raises:
        UnknownNameError: An unknown name (the message lists the tasks).
        InvalidInputError: Parameters the task does not take, or bad values.
    """
    if not isinstance(name, str) or name not in TASKS:
        raise UnknownNameError("task", str(name), TASKS)
    try:
        return TASKS[name](**params)  # type: ignore[arg-type,unused-ignore]
    except TypeError as exc:
        raise InvalidInputError(f"the {name!r} task takes no parameters {sorted(params)}") from exc


def as_task(task: object = "position", **params: object) -> Task:
    """A :class:`Task` from a task (returned as is), a name, or a ``params()`` dict.

    Raises:
        UnknownNameError: An unknown name.
        InvalidInputError: Parameters the task does not take, or bad values.
    """
    if isinstance(task, Task):
        return task
    if isinstance(task, dict):
        params = {**{k: v for k, v in task.items() if k != "name"}, **params}
        task = task.get("name")
    return make_task(task, **params)  # type: ignore[arg-type]


__all__ = [
    "ORIENTATION",
    "POSITION",
    "ROTATION_TOLERANCE",
    "TASKS",
    "ErrorMeasure",
    "ErrorRecord",
    "PoseSpace",
    "PoseTask",
    "PositionSpace",
    "PositionTask",
    "Stepper",
    "Task",
    "TrainingSpace",
    "as_task",
    "available_tasks",
    "make_task",
    "pose_targets",
]
