"""What every experiment shares: the simulated arm, timing, bounds and metrics."""

from __future__ import annotations

import time
from collections.abc import Callable
from functools import partial

import numpy as np

from ..controller import Controller
from ..exceptions import PowercubeSnacError, StepFailure
from ..robots.robot import Robot
from .records import Trajectory, finite_or_none


def timed_call(call: Callable[[], np.ndarray], times: list[float]) -> np.ndarray:
    """Run one controller call, its wall time appended to ``times`` [us].

    Raises:
        StepFailure: The controller raised one of the package's errors or
            returned a non-finite step.
    """
    start = time.perf_counter()
    try:
        dq = call()
    except PowercubeSnacError as exc:
        raise StepFailure(f"{type(exc).__name__}: {exc}") from exc
    times.append((time.perf_counter() - start) * 1e6)
    if not np.all(np.isfinite(dq)):
        raise StepFailure("the controller returned a non-finite step")
    return dq


def timed_step(controller: Controller, q: np.ndarray, x_d: object, times: list[float]) -> np.ndarray:
    """``controller.step(q, x_d)`` through :func:`timed_call`."""
    return timed_call(partial(controller.step, q, x_d), times)


def move(robot: Robot, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """The simulated arm: theta + dtheta, stopped at the hardware limits."""
    return np.clip(q + dq, robot.lower, robot.upper)


def common_metrics(
    trajectories: list[Trajectory], lower: np.ndarray, upper: np.ndarray, controller: Controller
) -> dict[str, object]:
    """Metrics every experiment reports: joint ranges, violations, cost, time, counters."""
    Q = np.concatenate([t.q for t in trajectories])
    outside = np.any((lower >= Q) | (upper <= Q), axis=1)
    costs = np.array([t.cost for t in trajectories])
    commanded = [t.commanded_cost for t in trajectories if t.commanded_cost is not None]
    finite = np.isfinite(costs)
    times = np.concatenate([t.step_us for t in trajectories])
    notes = []
    if not finite.all():
        notes.append(
            f"integral_cost is null: {int((~finite).sum())} of {len(costs)} runs reached a joint "
            "bound, where the joint-limit cost is infinite"
        )
    failures = [t.failure for t in trajectories if t.failure]
    if failures:
        notes.append(f"{len(failures)} runs stopped early: {failures[0]}")
    safeguard = getattr(controller, "safeguard", None)
    critic = getattr(controller, "critic", None)
    return {
        "joint_min_rad": Q.min(axis=0).tolist(),
        "joint_max_rad": Q.max(axis=0).tolist(),
        "limit_violations": int(outside.sum()),
        "integral_cost": finite_or_none(costs.mean()),
        "integral_cost_finite_runs": int(finite.sum()),
        "integral_cost_commanded": finite_or_none(float(np.mean(commanded))) if commanded else None,
        "step_us_median": float(np.median(times)) if times.size else None,
        "runs": len(trajectories),
        "safeguard_activations": int(getattr(safeguard, "activations", 0)),
        "clearance_safeguard_activations": int(
            getattr(getattr(controller, "clearance_safeguard", None), "activations", 0)
        ),
        "critic_clamped_steps": int(getattr(critic, "clamped_count", 0)),
        "notes": notes,
    }
