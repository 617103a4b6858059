"""Moore-Penrose minimum-norm motion: dtheta = J^+ K e (SPEC section 5)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import ClassVar

import numpy as np

from powercube_snac import paper
from powercube_snac.controller import Controller
from powercube_snac.exceptions import InvalidInputError, UnknownNameError
from powercube_snac.robots.robot import Robot
from powercube_snac.tasks import Task

#: How the pseudoinverse is applied: the SVD (the paper's) or the normal equations.
METHODS: tuple[str, ...] = ("svd", "cholesky")
#: Feedback gains K the tuning search tries for the baselines.
TUNING_GAINS = (0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0)


def check_gain(gain: float) -> float:
    """Return the feedback gain K if it lies in (0, 1]."""
    if not 0.0 < gain <= 1.0:
        raise InvalidInputError(f"gain K must be in (0, 1], got {gain}")
    return float(gain)


def check_method(method: str) -> bool:
    """Whether ``method`` (one of :data:`METHODS`) solves the normal equations by Cholesky.

    Raises:
        UnknownNameError: ``method`` is neither ``"svd"`` nor ``"cholesky"``.
    """
    if method not in METHODS:
        raise UnknownNameError("method", method, METHODS)
    return method == "cholesky"


class MinimumNorm(Controller):
    """The smallest joint step that moves the task value (tip position, or pose) by K e.

    ``method="svd"`` applies the SVD pseudoinverse (singular values below
    ``rcond * sigma_max`` dropped); ``"cholesky"`` solves the m x m normal
    equations ``J J^T y = K e`` and takes ``J^T y`` (the same step where J has
    full rank; where ``J J^T`` is not numerically positive definite the SVD
    answers). The numpy kernel calls LAPACK (``dgesdd``, ``dposv``), the
    compiled one its own m x m solves (``powercube_snac.kernels``; m = 3 for the position, 6 for the pose).

    Attributes:
        gain: K, the share of the error corrected per step.
        rcond: Relative cutoff of small singular values.
        method: ``"svd"`` or ``"cholesky"``.
    """

    name = "minimum-norm"
    paper_params: ClassVar[Mapping[str, float]] = {"gain": paper.K_QUADRATIC}
    tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {"gain": TUNING_GAINS}
    pose_tuning_grid: ClassVar[Mapping[str, tuple[float, ...]]] = {"gain": TUNING_GAINS}

    def __init__(
        self,
        robot: Robot,
        *,
        gain: float = paper.K_QUADRATIC,
        rcond: float = 1e-10,
        method: str = "svd",
        kernel: str = "auto",
        task: str | Task = "position",
    ) -> None:
        """Create the controller.

        Args:
            robot: Robot model.
            gain: K in (0, 1]; 0.5 like the quadratic SNAC.
            rcond: Singular values below ``rcond * sigma_max`` are ignored.
            method: ``"svd"`` (default) or ``"cholesky"``.
            kernel: Backend: ``"auto"`` (compiled if built), ``"numpy"`` or ``"compiled"``.
            task: ``"position"`` (the tip position, the default), ``"pose"`` (position and
                orientation, 6-D) or a :class:`~powercube_snac.tasks.Task`; the law runs on
                its error ``x_d - x`` and Jacobian, in either kernel.

        Raises:
            UnknownNameError: Unknown ``method`` or ``kernel``.
            KernelNotBuiltError: ``kernel="compiled"`` but the extension was not built.
        """
        super().__init__(robot, kernel=kernel, task=task)
        self.gain = check_gain(gain)
        self.rcond = float(rcond)
        self.method = method
        self._cholesky = check_method(method)
        self._task = self.kernel.task_step

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """Dtheta = J^+ K e."""
        return self._task(x, x_d, self.gain, J, None, 0.0, self.rcond, self._cholesky)
