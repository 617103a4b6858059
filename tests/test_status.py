"""Run statuses: reached, still converging, stuck at a limit, out of reach, stalled, failed."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.controllers import make_controller
from powercube_snac.experiments import run_positioning
from powercube_snac.experiments.status import RunStatus, arm_reach_of, run_status

START = np.array([0.3, 0.6, -0.2, 0.9, 0.1, 0.5, 0.0])


def _status(robot: ps.Robot, cost: ps.Cost, name: str, target: object, steps: int) -> RunStatus:
    controller = make_controller(name, robot, cost, critics=lambda c: ps.pretrained(c.name, robot))
    run = run_positioning(controller, cost, START, np.asarray(target, dtype=float), steps=steps)
    return run_status(run, robot, *cost.joint_bounds(robot)).status


def test_reached_and_still_converging(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    assert _status(robot, quadratic, "snac", ps.paper.FIXED_TARGET, 60) is RunStatus.REACHED
    assert _status(robot, quadratic, "snac", ps.paper.FIXED_TARGET, 4) is RunStatus.CONVERGING


def test_out_of_reach(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    reach = arm_reach_of(robot)
    assert reach.reach == pytest.approx(0.3815 + 0.3085 + 0.2656, abs=0.01)  # the stretched arm, SPEC 1
    assert _status(robot, quadratic, "minimum-norm", [2.0, 0.0, 0.5], 60) is RunStatus.OUT_OF_REACH


def test_stuck_at_a_limit(robot: ps.Robot, joint_limit: ps.JointLimitCost) -> None:
    # A target 0.15 m from the shoulder needs the elbow folded past theta_4 = 1.25 (eq. 20).
    controller = make_controller("qp", robot, joint_limit)
    run = run_positioning(controller, joint_limit, START, np.array([0.15, 0.0, 0.368]), steps=200)
    report = run_status(run, robot, *joint_limit.joint_bounds(robot))
    assert report.status is RunStatus.AT_LIMIT and 3 in report.blocking_joints


def test_a_stalled_and_a_failed_run(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    controller = make_controller("minimum-norm", robot, quadratic)
    run = run_positioning(controller, quadratic, START, ps.paper.FIXED_TARGET, steps=3)
    lower, upper = quadratic.joint_bounds(robot)
    # A run that never moved from an inner configuration, target in reach: nothing to blame.
    frozen = dataclasses.replace(
        run, q=np.repeat(run.q[:1], len(run.q), axis=0), x=np.repeat(run.x[:1], len(run.x), axis=0)
    )
    assert run_status(frozen, robot, lower, upper).status is RunStatus.STALLED
    failed = dataclasses.replace(run, failure="SolverError: infeasible")
    assert run_status(failed, robot, lower, upper).status is RunStatus.FAILED


def test_progress_counts_from_the_last_target_jump(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    controller = make_controller("minimum-norm", robot, quadratic)
    run = run_positioning(controller, quadratic, START, ps.paper.FIXED_TARGET, steps=40)
    jumped = dataclasses.replace(run, x_d=np.vstack([run.x_d[:-2], np.tile([0.5, -0.1, 0.1], (2, 1))]))
    report = run_status(jumped, robot, *quadratic.joint_bounds(robot))
    # The error to the new target is measured over the 2 steps since the jump, not the 10 before.
    assert report.status in (RunStatus.CONVERGING, RunStatus.STALLED)
    assert report.final_error > 0.05


def test_positioning_metrics_count_the_statuses(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    from powercube_snac.experiments import random_targets

    metrics = random_targets(
        make_controller("minimum-norm", robot, quadratic), quadratic, runs=6, steps=40
    ).metrics
    assert sum(metrics.run_statuses.values()) == 6 and set(metrics.run_statuses) <= {
        s.value for s in RunStatus
    }
    assert metrics.to_json()["run_statuses"] == metrics.run_statuses
