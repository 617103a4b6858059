"""Exceptions of powercube-snac.

Every error the package raises on purpose derives from
:class:`PowercubeSnacError`, and also from the built-in class an ordinary
``except`` clause would expect (``ValueError``, ``KeyError``, ...). Each
message says what went wrong and what to do about it.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import ClassVar


class PowercubeSnacError(Exception):
    """Base class of every exception raised by powercube-snac."""


class URDFError(PowercubeSnacError, ValueError):
    """A URDF file is missing, unreadable or not a URDF Pinocchio can build."""

    def __init__(self, source: str, reason: str) -> None:
        """Create the exception.

        Args:
            source: Path of the file, or a short description of the string.
            reason: What is wrong with it and what to do.
        """
        self.source = source
        self.reason = reason
        super().__init__(f"cannot load URDF {source}: {reason}")


class FrameNotFound(PowercubeSnacError, KeyError):
    """The requested tip frame is not a frame of the robot model."""

    def __init__(self, name: str, frames: Sequence[str]) -> None:
        """Create the exception.

        Args:
            name: Frame that was asked for.
            frames: Names of the frames that do exist.
        """
        self.name = name
        self.frames = list(frames)
        self.message = f"frame {name!r} is not in the robot model; pass one of: " + ", ".join(self.frames)
        super().__init__(self.message)

    def __str__(self) -> str:
        """Return the message without the quotes KeyError adds."""
        return self.message


class JointLimitError(PowercubeSnacError, ValueError):
    """A joint on the chain has no finite position limits where they are needed."""

    def __init__(self, joints: Iterable[str], reason: str) -> None:
        """Create the exception.

        Args:
            joints: Names of the offending joints.
            reason: What is wrong and how to fix it.
        """
        self.joints = list(joints)
        super().__init__(f"joints {self.joints}: {reason}")


class InvalidInputError(PowercubeSnacError, ValueError):
    """An argument has the wrong shape, is not finite, or is out of range."""


class TipFrameError(InvalidInputError):
    """The tip frame is not moved by the chain: fixed to the world, or on another branch."""


class NotRedundantError(PowercubeSnacError, ValueError):
    """The robot has too few joints to be redundant for a 3-D position task."""

    def __init__(self, nq: int) -> None:
        """Create the exception.

        Args:
            nq: Number of joints on the chain.
        """
        self.nq = nq
        super().__init__(
            f"the chain has {nq} joints; a 3-D position task needs at least 4 "
            "to be redundant (redundancy resolution has nothing to resolve). "
            "Pick a tip frame further down a longer chain."
        )


class WorkspaceError(PowercubeSnacError, ValueError):
    """A box of tip positions is not (or hardly) reachable by the arm."""


class _FileError(PowercubeSnacError, ValueError):
    """A file of the package's own format (``kind``) cannot be used."""

    kind: ClassVar[str] = "file"

    def __init__(self, path: str, reason: str) -> None:
        """Create the exception.

        Args:
            path: The file.
            reason: What is wrong and what to do.
        """
        self.path = path
        super().__init__(f"{self.kind} {path}: {reason}")


class CriticFileError(_FileError):
    """A saved critic file is missing, corrupt or of an unknown format."""

    kind = "critic file"


class SceneError(PowercubeSnacError, ValueError):
    """A scene (obstacles, self-collision setting) is malformed, in Python or in its JSON file.

    Attributes:
        source: The file, or ``None`` for a scene built in Python.
        reason: What is wrong and what to do.
    """

    def __init__(self, reason: str, source: str | None = None) -> None:
        """Create the exception.

        Args:
            reason: What is wrong and what to do.
            source: The scene file, if the scene came from one.
        """
        self.source = source
        self.reason = reason
        super().__init__(f"scene {source}: {reason}" if source else f"scene: {reason}")


class CollisionModelError(PowercubeSnacError, ValueError):
    """A robot's collision geometry cannot be built (no URDF behind it, a mesh not found, ...)."""


class RobotMismatchError(PowercubeSnacError, ValueError):
    """A critic was trained for another robot (kinematic chain) or cost."""


class TaskMismatchError(RobotMismatchError):
    """A critic was trained for another task (position or pose) than the one asked for.

    Attributes:
        trained: The critic's task, as its ``repr`` (``PoseTask(length=1.0)``, ...).
        wanted: The task asked for.
    """

    def __init__(self, trained: str, wanted: str, source: str = "the critic") -> None:
        """Create the exception.

        Args:
            trained: The critic's task.
            wanted: The task asked for.
            source: What holds the critic (a file path, ...), for the message.
        """
        self.trained, self.wanted = trained, wanted
        super().__init__(
            f"{source} was trained for the task {trained}, not {wanted}; load or train a critic for "
            f"{wanted} (ps.train(robot, cost, task=...), `python -m powercube_snac.training --task ...`), "
            "or leave task= out to use the critic's own task"
        )


class TrainingDivergedError(PowercubeSnacError, ArithmeticError):
    """Critic training produced non-finite weights (learning rate too large)."""


class TrainingWarning(UserWarning):
    """A critic came out of training worse than it went in (see the message); not an error."""


class SolverNotFound(PowercubeSnacError, KeyError):
    """A QP solver name is not installed or not known to qpsolvers."""

    def __init__(self, name: str, available: Sequence[str]) -> None:
        """Create the exception.

        Args:
            name: Solver that was asked for.
            available: Solvers qpsolvers can use on this machine.
        """
        self.name = name
        self.available = list(available)
        self.message = (
            f"QP solver {name!r} is not available; installed: {self.available}. "
            f"Install it (e.g. `pip install qpsolvers[{name}]`) or pick an installed one."
        )
        super().__init__(self.message)

    def __str__(self) -> str:
        """Return the message without the quotes KeyError adds."""
        return self.message


class SolverError(PowercubeSnacError, RuntimeError):
    """A QP solver failed to return a solution."""


class UnknownNameError(PowercubeSnacError, KeyError):
    """A controller, cost or experiment name is not one of the known names."""

    def __init__(self, kind: str, name: str, valid: Iterable[str]) -> None:
        """Create the exception.

        Args:
            kind: What was being named ("controller", "cost", ...).
            name: The unknown name.
            valid: The names that are accepted.
        """
        self.kind = kind
        self.name = name
        self.valid = sorted(valid)
        self.message = f"unknown {kind} {name!r}; valid {kind}s: {', '.join(self.valid)}"
        super().__init__(self.message)

    def __str__(self) -> str:
        """Return the message without the quotes KeyError adds."""
        return self.message


class VisionError(PowercubeSnacError, ValueError):
    """A camera cannot see a point (behind it or outside its image), or views cannot be triangulated."""


class StepFailure(PowercubeSnacError, RuntimeError):
    """A controller could not produce a usable step: the run stops and its record says why."""


class ConcurrentUseError(PowercubeSnacError, RuntimeError):
    """A controller stepped from a second thread while another thread's run holds it."""

    def __init__(self, controller: str) -> None:
        """Create the exception.

        Args:
            controller: The controller's ``repr``.
        """
        super().__init__(
            f"{controller} is in use by another thread (a controller keeps per-run state: "
            "previous step, solver configuration, buffers); build one controller per thread, "
            "or hand it over: reset() in the thread that holds it once its run is done frees it"
        )


class ExperimentNotApplicable(PowercubeSnacError, ValueError):
    """An experiment cannot run with this robot or controller (the comparison skips it and says why)."""


class KernelNotBuiltError(PowercubeSnacError, ImportError):
    """A hot-path backend was asked for by name but was not built with the package."""

    def __init__(self, name: str, reason: str) -> None:
        """Create the exception.

        Args:
            name: The backend asked for (``"compiled"``).
            reason: Why its import failed.
        """
        super().__init__(
            f"the {name!r} kernel is not built ({reason}). It is compiled by `pip install .` "
            "(or `pip install -e .`) when a C compiler and the Python headers are present "
            "(Debian/Ubuntu: `apt-get install gcc python3-dev`); install them and reinstall "
            "powercube-snac, or use kernel='auto' or kernel='numpy' (same results, slower)."
        )
        # ImportError.__init__ resets ``name``, so set it afterwards.
        self.name = name
        self.reason = reason


class BenchmarkFileError(_FileError):
    """A benchmark JSON file is missing, unreadable or not in its format.

    The format is pytest-benchmark's (``bench-report``) or the benchmark command's
    (:func:`powercube_snac.benchmarking.load_json`).
    """

    kind = "benchmark file"


class TableFileError(_FileError):
    """A table file (:func:`powercube_snac.tables.load_tables`) is missing, unreadable or malformed."""

    kind = "table file"


class ComparisonFileError(_FileError):
    """A ``compare --json`` file is missing, unreadable or not a compare document."""

    kind = "compare JSON file"


class ViewerDependencyError(PowercubeSnacError, ImportError):
    """Something the 3-D viewer or its browser check needs is not installed."""

    def __init__(self, package: str, needed_for: str, install: str) -> None:
        """Create the exception.

        Args:
            package: What is missing (``"meshcat"``, ``"playwright"``, ``"chromium"``).
            needed_for: What it is needed for.
            install: The command that installs it.
        """
        super().__init__(
            f"{package} is not installed, and {needed_for} needs it; `{install}` and run it again"
        )
        # ImportError.__init__ resets ``name``, so set it afterwards.
        self.name = package
        self.install = install


class PeerDependencyError(PowercubeSnacError, ImportError):
    """A peer library the comparison runs beside the baselines (Pink, mink) is not installed."""

    def __init__(self, package: str, needed_for: str) -> None:
        """Create the exception.

        Args:
            package: The missing module (``"pink"``, ``"mink"``, ``"mujoco"``, ``"daqp"``).
            needed_for: What it is needed for.
        """
        install = 'pip install "powercube-snac[bench]"'
        super().__init__(
            f"{package} is not installed, and {needed_for} needs it; `{install}` and run it again"
        )
        # ImportError.__init__ resets ``name``, so set it afterwards.
        self.name = package
        self.install = install


class EngineNotInstalledError(PowercubeSnacError, ImportError):
    """The parallel engine (Dask distributed) was asked for by name or address but is not installed."""

    def __init__(self, needed_for: str, reason: str) -> None:
        """Create the exception.

        Args:
            needed_for: What needs the engine (``"joining the cluster at tcp://..."``).
            reason: Why its import failed.
        """
        self.install = 'pip install "powercube-snac[distributed]"'
        super().__init__(
            f"the parallel engine (Dask distributed) is not installed ({reason}), and {needed_for} "
            f"needs it; `{self.install}` and run it again, or run in-process (leave the cluster "
            "options out)"
        )
        # ImportError.__init__ resets ``name``, so set it afterwards.
        self.name = "distributed"
        self.reason = reason


class ClusterError(PowercubeSnacError, ValueError):
    """A cluster cannot be joined or used: no scheduler at the address, no workers, a mismatched worker."""


class JobInputError(InvalidInputError):
    """An input of a job cannot be part of its key (see :mod:`powercube_snac.engine.keys`).

    Attributes:
        path: Where in the job's inputs the value sits (``"inputs.cost.params"``).
        kind: The type of the value.
    """

    def __init__(self, path: str, kind: str, reason: str) -> None:
        """Create the exception.

        Args:
            path: Where in the job's inputs the value sits.
            kind: The type of the value.
            reason: What is wrong and what to do.
        """
        self.path, self.kind = path, kind
        super().__init__(f"job input {path} ({kind}): {reason}")


class ResultStoreError(_FileError):
    """A result store cannot be used: its folder is a file, or another run holds it."""

    kind = "result store"


class EngineWarning(UserWarning):
    """The engine ran slower but correctly: in-process without the engine, a stored result recomputed."""
