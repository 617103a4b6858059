"""What the experiments of a comparison run with: seeds, sizes, the places of the setup."""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import paper
from .paths import STARTS as ELLIPSE_STARTS
from .paths import EllipsePath
from .setup import Setup, WatchedJoint
from .stereo import StereoSetup

if TYPE_CHECKING:
    from ..controller import Controller
    from ..costs import Cost
    from ..scenes import Scene


@dataclass(frozen=True)
class Settings:
    """What the experiments are run with.

    Attributes:
        seed: Seed of every random start and target.
        runs: Random starts (fixed target), start-target pairs (random targets) and
            paths (tracking).
        steps: Steps of a positioning run.
        cycles: Ellipse cycles.
        box: Box of starts and targets [m] (the critic's box).
        fixed_target: Target position of the fixed-target experiment [m].
        ellipse: The ellipse.
        ellipse_start: Start configuration of the ellipse (``None``: IK, see ``ellipse_start``).
        stereo: Rig, real arm and prediction of the stereo-ellipse experiment.
        optimal: Add the ``optimal`` reference row (the optimum of the integral cost, run by
            run) and the controllers' cost ratios to it after the positioning experiments
            (:mod:`powercube_snac.optimal`).
        ellipse_starts: Seeded starts of the ``ellipse-starts`` experiment.
        tuned: Tuned gains by (experiment row, cost, controller)
            (:func:`powercube_snac.comparison.tuning.load_tuned`); each entry adds a
            ``tuned`` row beside the controller's ``paper`` row. ``None``: none.
        watched_joint: The joint whose range the tables and figures show, from the setup
            (the paper's theta_4); ``None``: none.
        figures: The paper's figures of the setup's experiments, keyed by (experiment,
            cost) (:data:`powercube_snac.paper.FIGURES` for the paper's setup; empty for
            another arm's).
        scene: Obstacles around the arm in every experiment without scenes of its own
            (``compare --scene FILE``): its rows gain the collision metrics, its starts
            are collision-free (:mod:`powercube_snac.experiments.clearance`). ``None``: none.
        scene_bounds: Joint bounds [rad] of the starts and IK checks of the experiments
            with scenes of their own, the same for every cost (the setup's strictest:
            the paper's theta_4 bound); ``None``: the robot's limits.
        scene_count: Scenes of the seeded scene families.
        controller_for: Builds the row's controller for a cost in another scene (the
            comparison passes ``make_controller`` for the row); an experiment with scenes
            of its own builds one per scene with it. ``None``: the controller given runs
            in every scene as it is.
    """

    seed: int = 0
    runs: int = 50
    steps: int = 150
    cycles: int = 1
    box: tuple[np.ndarray, np.ndarray] = (paper.CUBE_LOWER, paper.CUBE_UPPER)
    fixed_target: np.ndarray = field(default_factory=lambda: paper.FIXED_TARGET.copy())
    ellipse: EllipsePath = field(default_factory=EllipsePath)
    ellipse_start: np.ndarray | None = None
    stereo: StereoSetup = field(default_factory=StereoSetup)
    optimal: bool = True
    ellipse_starts: int = ELLIPSE_STARTS
    tuned: Mapping[tuple[str, str, str], Mapping[str, float]] | None = None
    watched_joint: WatchedJoint | None = None
    figures: Mapping[tuple[str, str], Mapping[str, Any]] = field(default_factory=dict)
    scene: Scene | None = None
    scene_bounds: tuple[np.ndarray, np.ndarray] | None = None
    scene_count: int = 50
    controller_for: Callable[[Cost], Controller] | None = None

    @classmethod
    def of(cls, setup: Setup, **run: Any) -> Settings:
        """Settings placing the experiments by ``setup``; ``run``: the rest.

        The setup gives the box, the fixed target, the ellipse, the watched joint
        and the paper's figures.
        """
        return cls(
            box=setup.box,
            fixed_target=setup.fixed_target,
            ellipse=setup.ellipse,
            watched_joint=setup.watched_joint,
            figures=setup.figures,
            scene_bounds=setup.scene_bounds,
            **run,
        )
