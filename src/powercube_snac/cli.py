"""What the commands share: the robot of ``--urdf``/``--tip``, one-line errors, checked number types.

argparse prints the usage and the error over two lines; a command here prints
``error: ... (see ... --help)`` on one line of stderr and exits with status 2, as
it does for the package's own errors, so a script can tell a bad call from a
failed run by the status and show the line as it is.
"""

from __future__ import annotations

import argparse
import contextlib
import math
import os
import signal
import sys
import tempfile
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, NoReturn

from .exceptions import EngineWarning, InvalidInputError, TrainingWarning
from .robots.examples import EXAMPLE_ROBOTS, example_robot, example_robot_data_path
from .robots.powercube import powercube, powercube_urdf
from .robots.robot import Robot

#: Exit status of a command called with bad arguments (argparse's, kept for every bad input).
USAGE_ERROR = 2


def load_robot(urdf: Path | None, tip: str | None, robot: str | None = None) -> Robot:
    """The PowerCube, the example arm ``robot``, or the chain of ``urdf`` ending at ``tip``.

    Raises:
        InvalidInputError: ``--tip`` without ``--urdf`` or the other way round, or
            ``--robot`` with ``--urdf``.
        UnknownNameError: ``robot`` is not one of :data:`~powercube_snac.robots.examples.EXAMPLE_ROBOTS`.
    """
    if robot is not None:
        if urdf is not None or tip is not None:
            raise InvalidInputError("--robot names an example arm; give either it or --urdf/--tip")
        return example_robot(robot)
    if urdf is None:
        if tip is not None:
            raise InvalidInputError("--tip needs --urdf")
        return powercube()
    if tip is None:
        raise InvalidInputError("--urdf needs --tip FRAME (the frame whose origin is the tool tip)")
    return Robot.from_urdf(urdf, tip=tip)


def robot_urdf(urdf: Path | None, robot: str | None) -> Path | str:
    """The URDF of :func:`load_robot`'s choice: ``urdf``, the example arm's file or the PowerCube's text."""
    if urdf is not None:
        return urdf
    if robot is not None:
        return example_robot_data_path(EXAMPLE_ROBOTS[robot][0])
    return powercube_urdf()


def other_arm(args: argparse.Namespace) -> bool:
    """Whether the command runs another arm than the PowerCube (``--urdf`` or ``--robot``)."""
    return getattr(args, "urdf", None) is not None or getattr(args, "robot", None) is not None


class CommandParser(argparse.ArgumentParser):
    """An :class:`argparse.ArgumentParser` that reports a bad argument in one line."""

    def error(self, message: str) -> NoReturn:
        """Print ``error: message (see prog --help)`` on one line of stderr and exit with status 2."""
        line = " ".join(message.split())
        self.exit(USAGE_ERROR, f"error: {line} (see {self.prog} --help)\n")


def report_error(exc: BaseException) -> int:
    """Print a package error as one line on stderr; return the exit status of a bad call."""
    print("error: " + " ".join(str(exc).split()), file=sys.stderr)
    return USAGE_ERROR


@contextlib.contextmanager
def warnings_as_lines() -> Iterator[None]:
    """Inside: a :class:`TrainingWarning` or an :class:`EngineWarning` prints as one ``warning:`` line.

    Other warnings print as usual.
    """
    with warnings.catch_warnings():
        shown = warnings.showwarning

        def show(message: Warning | str, category: type[Warning], *args: Any, **kwargs: Any) -> None:
            if issubclass(category, (TrainingWarning, EngineWarning)):
                print("warning: " + " ".join(str(message).split()), file=sys.stderr)
            else:
                shown(message, category, *args, **kwargs)

        warnings.showwarning = show
        yield


def positive_int(text: str) -> int:
    """An integer >= 1 (argparse ``type``)."""
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {text!r}")
    return value


def non_negative_int(text: str) -> int:
    """An integer >= 0 (argparse ``type``: seeds)."""
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be an integer >= 0, got {text!r}")
    return value


def finite_float(text: str) -> float:
    """A finite number (argparse ``type``)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be a finite number, got {text!r}")
    return value


def positive_float(text: str) -> float:
    """A finite number > 0 (argparse ``type``)."""
    value = finite_float(text)
    if not value > 0.0:
        raise argparse.ArgumentTypeError(f"must be a positive number, got {text!r}")
    return value


def output_file(text: str) -> Path:
    """A path a file can be written to, checked before any work (argparse ``type``).

    Not an existing directory, and a file can be created beside it (in the
    nearest existing folder on its way, which must be a folder).
    """
    path = Path(text)
    if text == "" or path.is_dir():
        raise argparse.ArgumentTypeError(f"{text!r} is a directory, not a file to write")
    if path.exists() and not os.access(path, os.W_OK):
        raise argparse.ArgumentTypeError(f"{text!r} exists and is not writable")
    _check_writable(path.parent, text)
    return path


def output_directory(text: str) -> Path:
    """A directory to write into: not an existing file, and writable (argparse ``type``)."""
    path = Path(text)
    if text == "" or (path.exists() and not path.is_dir()):
        raise argparse.ArgumentTypeError(f"{text!r} exists and is not a directory")
    _check_writable(path, text)
    return path


def _check_writable(folder: Path, text: str) -> None:
    """Create and remove a file in ``folder``, or in the nearest existing folder above it."""
    existing = folder.absolute()
    while not existing.exists():
        existing = existing.parent
    if not existing.is_dir():
        raise argparse.ArgumentTypeError(f"cannot write {text!r}: {str(existing)!r} is a file, not a folder")
    try:
        fd, probe = tempfile.mkstemp(dir=existing, prefix=".powercube-snac-probe.", suffix=".tmp")
    except OSError as exc:
        raise argparse.ArgumentTypeError(
            f"cannot write {text!r}: {exc.strerror} in {str(existing)!r}"
        ) from None
    os.close(fd)
    os.unlink(probe)


def run_command(main: Callable[[], int]) -> None:
    """Run a command's ``main`` as the process: exit with its status.

    SIGTERM and SIGHUP end the command as Ctrl-C does, by an exception, so every
    file being written removes its temporary file (:func:`~powercube_snac.files.write_atomically`);
    only SIGKILL, which no process can catch, leaves one behind.
    """
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _terminated)
    sys.exit(main())


def _terminated(signum: int, frame: object) -> None:
    raise SystemExit(128 + signum)


def port_number(text: str) -> int:
    """A TCP port, 0 (any free one) to 65535 (argparse ``type``)."""
    value = _integer(text)
    if not 0 <= value <= 65535:
        raise argparse.ArgumentTypeError(f"a port is in [0, 65535] (0: any free one), got {text!r}")
    return value


def _integer(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None


def add_robot_choice(parser: argparse.ArgumentParser) -> None:
    """Add ``--urdf``/``--tip`` and ``--robot`` (an example arm), read by :func:`load_robot`."""
    parser.add_argument("--urdf", type=Path, help="another robot: its URDF (default: the PowerCube)")
    parser.add_argument("--tip", help="tip frame of the --urdf robot")
    parser.add_argument(
        "--robot",
        choices=sorted(EXAMPLE_ROBOTS),
        help="another robot: an example-robot-data arm (powercube_snac.robots.examples), instead of --urdf",
    )


def add_robot_options(parser: argparse.ArgumentParser) -> None:
    """Add the options choosing the robot and its critics (``--urdf``, ``--tip``, ``--critic``, ...).

    ``compare``'s ``snac_factory`` reads them; ``view`` takes the same ones.
    """
    add_robot_choice(parser)
    parser.add_argument(
        "--critic",
        type=Path,
        action="append",
        default=[],
        metavar="FILE",
        help="trained critic (repeat for both costs); its box becomes the experiments' box",
    )
    parser.add_argument(
        "--train-targets",
        type=int,
        default=None,
        help="budget of the critic trained on the fly for a --urdf/--robot arm without --critic: targets "
        "of a zone critic (position) [50000], sampled configurations of a fitted rpc critic (pose) "
        "[the fit's default, 2000]",
    )
