"""Where a robot's experiments take place: the task box, the fixed target, the ellipse, the costs.

The paper's PowerCube setup (its cube, the fixed target (0.4, 0.1, 0.2) m, the
ellipse of eq. 18 with its documented start, theta_4 in (-1.25, 1.25) for
the joint-limit cost, eq. 20, theta_4 as the joint the tables watch, and the
paper's figures) is one value of :class:`Setup`, :func:`paper_setup`; any other
arm gets the same experiments placed at the same relative positions in its own
box (:meth:`Setup.fitted`), with no watched joint and no paper figures. Generic
code takes a setup; it never asks which robot it runs.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import lru_cache
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np

from .. import paper
from ..costs import Cost, make_cost
from ..robots.powercube import THETA4_INDEX, joint_limit_bounds, powercube
from ..robots.robot import Robot
from ..validation import as_box
from .paths import EllipsePath


class WatchedJoint(NamedTuple):
    """The joint whose range the tables and figures show (the paper's theta_4).

    Attributes:
        joint: Its index in the configuration.
        label: Its name in headers (``"theta4"``).
        bound: The bound drawn beside it [rad] (the joint-limit runs keep it inside +-bound).
    """

    joint: int
    label: str
    bound: float


@dataclass(frozen=True)
class Setup:
    """The task geometry of one robot's experiments, and its costs' parameters.

    Attributes:
        box: Box of starts, targets and critic zones [m], ``(lower, upper)``.
        fixed_target: Target position of the fixed-target experiment [m].
        ellipse: The ellipse (with the IK seed of its start, if it has one).
        cost_params: Per cost name, the parameters that differ from the defaults
            of :func:`powercube_snac.costs.make_cost` (e.g. the joint-limit bounds).
        watched_joint: The joint the tables and figures watch; ``None``: none.
        figures: The paper's figures of these experiments by (experiment, cost); empty
            for a setup the paper did not run.
        scene_bounds: Joint bounds [rad] the experiments with scenes of their own keep
            every cost's starts and IK checks in (the strictest of the costs'); ``None``:
            the robot's limits.
    """

    box: tuple[np.ndarray, np.ndarray]
    fixed_target: np.ndarray
    ellipse: EllipsePath
    cost_params: Mapping[str, Mapping[str, Any]] = field(default_factory=lambda: MappingProxyType({}))
    watched_joint: WatchedJoint | None = None
    figures: Mapping[tuple[str, str], Mapping[str, Any]] = field(default_factory=lambda: MappingProxyType({}))
    scene_bounds: tuple[np.ndarray, np.ndarray] | None = None

    @classmethod
    def fitted(cls, lower: object, upper: object) -> Setup:
        """The paper's experiments at the same places relative to another box.

        The fixed target keeps its relative position in the cube, the ellipse
        its centre and proportions (:meth:`EllipsePath.fitted`); costs keep the
        robot's own joint limits.
        """
        lo, hi = as_box(lower, upper)
        relative = (paper.FIXED_TARGET - paper.CUBE_LOWER) / (paper.CUBE_UPPER - paper.CUBE_LOWER)
        return cls(box=(lo, hi), fixed_target=lo + relative * (hi - lo), ellipse=EllipsePath.fitted(lo, hi))

    def cost(self, robot: Robot, name: str | Cost, **params: Any) -> Cost:
        """The cost ``name`` for ``robot``: this setup's parameters, then ``params`` (a cost: as it is).

        ``params`` gives what the setup cannot, such as the clearance cost's ``scene``.
        """
        if isinstance(name, Cost):
            return name
        return make_cost(robot, name, **{**self.cost_params.get(name, {}), **params})


#: theta_4, the joint of eq. (20): its range in the tables, its bound in the figures.
THETA4 = WatchedJoint(THETA4_INDEX, "theta4", paper.THETA4_LIMIT)


@lru_cache(maxsize=1)
def _paper_setup() -> Setup:
    lower, upper = joint_limit_bounds(powercube())
    return Setup(
        box=(paper.CUBE_LOWER.copy(), paper.CUBE_UPPER.copy()),
        fixed_target=paper.FIXED_TARGET.copy(),
        ellipse=EllipsePath(),
        cost_params=MappingProxyType(
            {
                "joint-limit": MappingProxyType({"lower": lower, "upper": upper}),
                "clearance": MappingProxyType({"lower": lower, "upper": upper}),
            }
        ),
        watched_joint=THETA4,
        figures=MappingProxyType(paper.FIGURES),
        scene_bounds=(lower, upper),
    )


def paper_setup() -> Setup:
    """The paper's PowerCube experiments (Section VI): cube, fixed target, ellipse, theta_4 bound."""
    return _paper_setup()
