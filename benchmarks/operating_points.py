"""The 12 600 ellipse operating points and the per-point callables every benchmark times.

Every benchmarked call computes dtheta at ONE operating point, cycling
through the points, so pytest-benchmark's statistics are per point. (A module
of its own, not conftest.py, so that ``pytest tests benchmarks`` does not mix
up the two folders' conftest modules.)
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

import powercube_snac as ps
from powercube_snac.controller import Controller
from powercube_snac.controllers import make_controller
from powercube_snac.experiments import EllipsePath, ellipse_start, run_ellipse

#: 100 cycles of the paper's ellipse, 126 instants each (SPEC section 6).
CYCLES = 100

#: Settings of every per-point benchmark: warm up, no garbage collection inside
#: the timed rounds, and at least one round per operating point (every point
#: is visited at least once, also by the slow QP methods).
POINT_BENCHMARK = {"warmup": True, "disable_gc": True, "max_time": 1.0, "min_rounds": 12_600}


@dataclass(frozen=True)
class OperatingPoints:
    """(q(t_k), x_d(t_{k+1})) of a recorded ellipse run, with the kinematics at q(t_k).

    Attributes:
        q: Configurations [rad], ``(n, nq)``.
        x_d: Targets [m], ``(n, 3)``.
        x: Tip positions at ``q`` [m], ``(n, 3)``.
        J: Jacobians at ``q``, as ``Robot.kinematics`` returns them.
    """

    q: np.ndarray
    x_d: np.ndarray
    x: np.ndarray
    J: list[np.ndarray]

    def __len__(self) -> int:
        return len(self.q)

    def law_arguments(self) -> Iterator[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
        """Endless ``(q, x, J, x_d)`` tuples, point after point."""
        return itertools.cycle(list(zip(self.q, self.x, self.J, self.x_d)))

    def step_arguments(self) -> Iterator[tuple[np.ndarray, np.ndarray]]:
        """Endless ``(q, x_d)`` tuples, point after point."""
        return itertools.cycle(list(zip(self.q, self.x_d)))


def record_points(robot: ps.Robot, quadratic: ps.Cost) -> OperatingPoints:
    """The 12 600 operating points of 100 ellipse cycles tracked by the minimum-norm controller."""
    controller = ps.baselines.MinimumNorm(robot)
    path = EllipsePath()
    trajectory, _ = run_ellipse(controller, quadratic, ellipse_start(robot, path), path=path, cycles=CYCLES)
    q, x_d = trajectory.q[:-1], trajectory.x_d[1:]
    assert len(q) == CYCLES * path.instants_per_cycle
    kinematics = [robot.kinematics(np.ascontiguousarray(qk), check=False) for qk in q]
    return OperatingPoints(
        q=q, x_d=x_d, x=np.array([x for x, _ in kinematics]), J=[J.copy() for _, J in kinematics]
    )


def per_point(controller: Controller, points: OperatingPoints, way: str) -> Callable[[], np.ndarray]:
    """A callable computing dtheta at the next operating point: the law given (x, J), or the full step."""
    controller.reset()
    if way == "law":
        law, laws = controller.control_law, points.law_arguments()
        return lambda: law(*next(laws))
    if way == "step":
        step, steps = controller.step, points.step_arguments()
        return lambda: step(*next(steps))
    raise ValueError(f"way must be 'law' or 'step', got {way!r}")


def describe(benchmark: object, method: str, way: str, points: OperatingPoints, **extra: object) -> None:
    """Label a benchmark for ``python -m powercube_snac bench-report``."""
    benchmark.extra_info.update({"method": method, "way": way, "points": len(points), **extra})  # type: ignore[attr-defined]


#: The baselines timed in the numpy and the compiled tier (the QP is its own tier).
TIERED_BASELINES: tuple[type[Controller], ...] = (
    ps.baselines.MinimumNorm,
    ps.baselines.DampedLeastSquares,
    ps.baselines.NullspaceGradient,
    ps.baselines.WeightedLeastNorm,
)

#: Tiers of Tables III and IV: each law in the numpy kernel, in the compiled one, and the QP on its own.
TIERS: tuple[str, ...] = ("numpy", "compiled")


@dataclass(frozen=True)
class Method:
    """One row of Table III/IV: a method in one tier.

    Attributes:
        method: Report name (``snac``, ``minimum-norm-svd``, ...).
        tier: ``numpy``, ``compiled`` or ``qp``.
        controller: Controller name (``build_controller``), or ``snac``.
        options: Keyword arguments of the baseline beyond ``kernel`` (``method=...``).
    """

    method: str
    tier: str
    controller: str
    options: tuple[tuple[str, str], ...] = ()

    @property
    def id(self) -> str:
        return self.method if self.tier == "qp" else f"{self.method}-{self.tier}"

    def build(self, robot: ps.Robot, cost: ps.Cost) -> Controller:
        """The controller, on the kernel of its tier; the QP as the comparison builds it."""
        if self.controller == "snac":
            return ps.pretrained(cost.name, robot, kernel=self.tier)
        if self.tier == "qp":
            return make_controller(self.controller, robot, cost)
        cls = {c.name: c for c in TIERED_BASELINES}[self.controller]
        kwargs: dict[str, Any] = {"gain": ps.paper.K_QUADRATIC, "kernel": self.tier, **dict(self.options)}
        if self.controller in ("nullspace-gradient", "weighted-least-norm"):
            lower, upper = cost.joint_bounds(robot)
            kwargs.update(lower=lower, upper=upper)
        return cls(robot, **kwargs)


def tiered(*rows: tuple[str, str, tuple[tuple[str, str], ...]]) -> list[Method]:
    """Every ``(method, controller, options)`` in every tier, then the QP in its own."""
    methods = [Method(m, tier, c, o) for m, c, o in rows for tier in TIERS]
    return [*methods, Method("qp", "qp", "qp")]


def time_method(
    benchmark: Any, method: Method, way: str, robot: ps.Robot, cost: ps.Cost, points: OperatingPoints
) -> None:
    """Time one method of Table III/IV at the operating points, labelled for the report.

    The labels: ``method``, ``tier`` and the kernel the controller uses.
    """
    controller = method.build(robot, cost)
    assert method.tier == "qp" or controller.kernel.name == method.tier
    describe(benchmark, method.method, way, points, tier=method.tier, kernel=controller.kernel.name)
    dq = benchmark(per_point(controller, points, way))
    assert dq.shape == (robot.nq,)
