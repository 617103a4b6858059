"""Trade-off fronts: ``python -m powercube_snac fronts --plot DIR``.

One weighting (Q = R = I) decides the integral-cost table's winner. This sweeps
each controller's one tuning parameter instead, and puts every setting at its
point (task error integral sum ||e_k||^2, motion integral sum ||dtheta_k||^2 of the
realised steps) over the random-target runs of the comparison (seed 0):

* SNAC: R_gain of R = R_gain I, a critic retrained for each value at a stated small
  budget (:data:`TRAIN_TARGETS` targets, seed 0); the shipped critic (R_gain = 1,
  500 000 targets) is the paper's setting;
* minimum norm, damped least squares, weighted least norm: K;
* nullspace gradient: k0 (K = 0.5); QP: its regularisation (K = 0.5).

A setting is on the front when no setting of any controller has both integrals
lower. Also the quadratic SNAC's steps to 0.1 mm against R_gain, and the R_gain (if
any) at which the paper's 20 steps are reached under the one rule of :mod:`.labels`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .. import paper
from ..controller import Controller
from ..controllers import controller_class, make_controller, pretrained
from ..costs import QuadraticCost
from ..experiments import random_targets
from ..experiments.records import ExperimentResult
from ..robots.robot import Robot
from ..training.loop import train
from .labels import reached
from .plots import save_figure, subplots

#: Targets each retrained SNAC critic gets (the shipped ones: 500 000).
TRAIN_TARGETS = 20_000
#: R_gain values of the SNAC sweep.
R_GAINS = (0.125, 0.25, 0.5, 1.0, 2.0, 4.0)


@dataclass(frozen=True)
class Sweep:
    """One controller's sweep: a gain of the controller, or the cost's R_gain with a critic retrained.

    Attributes:
        parameter: The swept parameter.
        values: Its values.
        retrain: Whether each value is the quadratic cost's ``R_gain`` with a critic
            trained for it (the SNAC family: its gains are its cost's), not a gain.
    """

    parameter: str
    values: tuple[float, ...]
    retrain: bool = False


#: The swept parameter and its values, per controller.
SWEEPS: dict[str, Sweep] = {
    "snac": Sweep("R_gain", R_GAINS, retrain=True),
    "minimum-norm": Sweep("gain", (0.1, 0.2, 0.3, 0.5, 0.7, 1.0)),
    "damped-least-squares": Sweep("gain", (0.1, 0.2, 0.3, 0.5, 0.7, 1.0)),
    "nullspace-gradient": Sweep("k0", (0.001, 0.01, 0.1, 1.0)),
    "weighted-least-norm": Sweep("gain", (0.1, 0.2, 0.3, 0.5, 0.7, 1.0)),
    "qp": Sweep("regularization", (1e-4, 1e-3, 1e-2, 0.1, 0.3, 1.0)),
}


@dataclass(frozen=True)
class FrontPoint:
    """One setting of one controller on the random-target runs.

    Attributes:
        controller: Controller name.
        parameter: The swept parameter.
        value: Its value.
        error_integral: Mean over the runs of sum_k ||e_k||^2 [m^2].
        motion_integral: Mean over the runs of sum_k ||q_{k+1} - q_k||^2 [rad^2].
        steps_to_accuracy_median: Median steps to 0.1 mm (``None``: most runs never got there).
        paper_setting: Whether this is the setting the comparison's ``paper`` row uses.
        on_front: No setting of any controller has both integrals lower.
        retrained: A critic retrained for this value (a retraining sweep), not a gain.
        shipped: The shipped critic at the paper's setting (a retraining sweep's one point).
    """

    controller: str
    parameter: str
    value: float
    error_integral: float
    motion_integral: float
    steps_to_accuracy_median: float | None
    paper_setting: bool
    on_front: bool = False
    retrained: bool = False
    shipped: bool = False


def integrals(result: ExperimentResult) -> tuple[float, float]:
    """Mean sum ||e_k||^2 and sum ||dtheta_k||^2 (realised steps) over the runs."""
    errors = [float(np.sum(t.error_norm[: len(t.dq)] ** 2)) for t in result.trajectories]
    motions = [float(np.sum(t.dq**2)) for t in result.trajectories]
    return float(np.mean(errors)), float(np.mean(motions))


def _point(
    controller: Controller,
    name: str,
    parameter: str,
    value: float,
    paper_setting: bool,
    runs: int,
    seed: int,
    **kind: bool,
) -> FrontPoint:
    """The point of one setting; ``kind``: ``retrained`` or ``shipped`` (:class:`FrontPoint`)."""
    cost = QuadraticCost(controller.robot.nq)
    result = random_targets(controller, cost, runs=runs, seed=seed)
    error, motion = integrals(result)
    steps = result.metrics["steps_to_0.1mm_median"]
    return FrontPoint(name, parameter, value, error, motion, steps, paper_setting, **kind)


def mark_front(points: Sequence[FrontPoint]) -> list[FrontPoint]:
    """``points`` with ``on_front`` set: not dominated in both integrals by any other point."""
    out = []
    for p in points:
        dominated = any(
            q.error_integral <= p.error_integral
            and q.motion_integral <= p.motion_integral
            and (q.error_integral < p.error_integral or q.motion_integral < p.motion_integral)
            for q in points
        )
        out.append(FrontPoint(**{**asdict(p), "on_front": not dominated}))
    return out


def sweep(
    robot: Robot,
    *,
    runs: int = 50,
    seed: int = 0,
    r_gains: Sequence[float] = R_GAINS,
    train_targets: int = TRAIN_TARGETS,
    controllers: Sequence[str] = tuple(SWEEPS),
    progress: Callable[[str], None] | None = None,
) -> list[FrontPoint]:
    """Every controller's sweep on the quadratic random-target runs (the PowerCube's critics).

    A retraining sweep (:attr:`Sweep.retrain`) also puts the shipped critic at its
    paper setting; its values are ``r_gains``.
    """
    points = []
    for name in controllers:
        plan = SWEEPS[name]
        if plan.retrain:
            shipped = pretrained("quadratic", robot)
            points.append(_point(shipped, name, plan.parameter, paper.R_GAIN, True, runs, seed, shipped=True))
        for value in r_gains if plan.retrain else plan.values:
            controller, label, is_paper = _swept(robot, name, plan, value, train_targets, seed)
            retrained = {"retrained": True} if plan.retrain else {}
            points.append(_point(controller, label, plan.parameter, value, is_paper, runs, seed, **retrained))
            if progress is not None:
                progress(f"{name} {plan.parameter}={value:g}")
    return mark_front(points)


def _swept(
    robot: Robot, name: str, plan: Sweep, value: float, train_targets: int, seed: int
) -> tuple[Controller, str, bool]:
    """The controller at one value of its sweep, its label and whether it is the paper's setting."""
    if plan.retrain:
        cost = QuadraticCost(robot.nq, R_gain=value)
        return (
            train(robot, cost, targets=train_targets, seed=seed, progress=False),
            f"{name} (retrained)",
            False,
        )
    paper_params = controller_class(name).paper_params
    params = {**paper_params, plan.parameter: value}
    controller = make_controller(name, robot, QuadraticCost(robot.nq), params=params)
    return controller, name, paper_params.get(plan.parameter) == value


def twenty_steps_r_gain(points: Sequence[FrontPoint]) -> float | None:
    """The largest retrained R_gain whose median steps to 0.1 mm reach the paper's 20 (10 % rule)."""
    figure = paper.FIGURES["random-targets", "quadratic"]["steps_to_0.1mm_median"]
    hits = [p.value for p in points if p.retrained and reached(p.steps_to_accuracy_median, figure)]
    return max(hits) if hits else None


def reading(points: Sequence[FrontPoint]) -> list[str]:
    """Plain sentences: who is on the front, over which error range, and SNAC's 20-step R_gain."""
    lines = []
    front = sorted((p for p in points if p.on_front), key=lambda p: p.error_integral)
    for name in dict.fromkeys(p.controller for p in points):
        mine = [p for p in front if p.controller == name]
        if mine:
            low, high = mine[0].error_integral, mine[-1].error_integral
            lines.append(
                f"{name}: {len(mine)} of its settings on the front, error integral {low:.3g}..{high:.3g} m^2"
            )
        else:
            lines.append(f"{name}: dominated everywhere")
    r_gain = twenty_steps_r_gain(points)
    lines.append(
        f"quadratic SNAC reaches the paper's 20 steps to 0.1 mm (within 10 %) at R_gain <= {r_gain:g}"
        if r_gain is not None
        else "no retrained R_gain reaches the paper's 20 steps to 0.1 mm (within 10 %)"
    )
    return lines


def plot(points: Sequence[FrontPoint], path: Path) -> Path:
    """The fronts (left) and the SNAC's steps to 0.1 mm against R_gain (right), as a PNG."""
    fig, (ax, ax2) = subplots(1, 2, figsize=(12, 4.8))
    for name in dict.fromkeys(p.controller for p in points):
        mine = sorted((p for p in points if p.controller == name), key=lambda p: p.motion_integral)
        if mine[0].shipped:  # the shipped critic: one point
            ax.plot(
                [mine[0].motion_integral], [mine[0].error_integral], "k*", ms=14, label=f"{name} (shipped)"
            )
            continue
        (line,) = ax.plot(
            [p.motion_integral for p in mine], [p.error_integral for p in mine], marker="o", ms=4, label=name
        )
        for p in mine:
            if p.paper_setting:
                ax.plot(p.motion_integral, p.error_integral, "*", ms=12, color=line.get_color())
    ax.set(
        xscale="log",
        yscale="log",
        xlabel="motion integral sum ||dtheta||^2 [rad^2] (realised, mean of runs)",
        ylabel="error integral sum ||e||^2 [m^2]",
        title="random targets: trade-off fronts (stars: paper settings)",
    )
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    snac = sorted((p for p in points if p.retrained), key=lambda p: p.value)
    steps = [np.nan if p.steps_to_accuracy_median is None else p.steps_to_accuracy_median for p in snac]
    ax2.semilogx([p.value for p in snac], steps, "o-", label=f"snac retrained ({TRAIN_TARGETS} targets)")
    ax2.axhline(20, color="k", ls=":", lw=0.8, label="paper: 20 steps")
    ax2.axhline(22, color="k", ls="--", lw=0.6, label="20 + 10 %")
    ax2.set(xlabel="R_gain", ylabel="steps to 0.1 mm (median)", title="quadratic SNAC: speed against R_gain")
    ax2.set_xticks([p.value for p in snac], [f"{p.value:g}" for p in snac])
    ax2.minorticks_off()
    ax2.legend(fontsize=7)
    ax2.grid(True, which="both", alpha=0.3)
    return save_figure(fig, path)


def to_json(points: Sequence[FrontPoint], runs: int, seed: int) -> dict[str, Any]:
    """The points and the reading."""
    return {
        "experiment": "random-targets",
        "cost": "quadratic",
        "runs": runs,
        "seed": seed,
        "train_targets": TRAIN_TARGETS,
        "points": [asdict(p) for p in points],
        "reading": reading(points),
    }
