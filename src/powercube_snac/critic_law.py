"""What a SNAC asks of its critic: the step law ``law(q, x, x_d, J, R, inverse) -> (dtheta, clamped)``.

Every critic kind answers :meth:`~ZoneLaw.snac_law` (the zone critic of eq. 12
through this mixin, the Rayleigh-premise critic of
:mod:`powercube_snac.critic_rpc` by its own method), so the controller never
asks which kind it holds. ``R`` holds R(theta), or R^-1 when ``inverse``;
``clamped`` says whether the critic evaluated outside its domain (a tip outside
the zone box).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from .kernels import Kernel

if TYPE_CHECKING:
    from .robots.robot import Robot

#: ``law(q, x, x_d, J, R, inverse) -> (dtheta, clamped)``: a critic's SNAC step.
StepLaw = Callable[
    [np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray, bool], tuple[np.ndarray, bool]
]


class ZoneLaw:
    """The SNAC step of a zone critic (eq. 12 and 13): ``kernel.snac_law`` on its current weights."""

    #: Its weights are learned by eq. (9) updates (training, the online SNAC); a fitted critic's are not.
    trainable: ClassVar[bool] = True
    kernel_inputs: Callable[[], tuple[np.ndarray, np.ndarray]]

    def snac_law(self, robot: Robot, kernel: Kernel, requested: str = "auto") -> StepLaw:
        """The step law in ``kernel`` (every tier has it: ``requested`` is any backend name).

        The weights are read at every step (``kernel_inputs``), so online and
        training updates are seen; the numbers are ``kernel.snac_law``'s.
        """
        law, inputs = kernel.snac_law, self.kernel_inputs

        def step(
            q: np.ndarray, x: np.ndarray, x_d: np.ndarray, J: np.ndarray, R: np.ndarray, inverse: bool
        ) -> tuple[np.ndarray, bool]:
            params, cells = inputs()
            return law(params, cells, x, x_d, J, R, inverse)

        return step
