"""The perturbed "real" PowerCube: built from DH rows with errors, joint offsets folded in."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest

import powercube_snac as ps
from powercube_snac.experiments import ellipse_start
from powercube_snac.robots.powercube import POWERCUBE_DH
from powercube_snac.robots.real_arm import (
    DEFAULT_KINEMATIC_ERROR,
    KinematicError,
    model_error,
    perturbed_robot,
    real_powercube,
)


def only(field: str, row: int, value: float) -> KinematicError:
    values = {name: [0.0] * 7 for name in ("d", "a", "alpha", "joint_offset")}
    values[field][row] = value
    return KinematicError(**values)  # type: ignore[arg-type]


def test_zero_error_rebuilds_the_powercube(robot: ps.Robot) -> None:
    exact = perturbed_robot(POWERCUBE_DH, KinematicError.zero(7), name="powercube")
    assert exact.identity == robot.identity
    assert ps.powercube().identity == real_powercube(DEFAULT_KINEMATIC_ERROR.scaled(0.0)).identity


def test_a_joint_offset_is_a_shifted_encoder(robot: ps.Robot, rng: np.random.Generator) -> None:
    delta = math.radians(0.5)
    for joint in (0, 3):
        real = real_powercube(only("joint_offset", joint, delta))
        for _ in range(10):
            q = rng.uniform(robot.lower, robot.upper) * 0.9
            shifted = q.copy()
            shifted[joint] += delta
            np.testing.assert_allclose(real.position(q), robot.position(shifted), atol=1e-12)


def test_a_tool_length_error_moves_the_tip_along_the_tool(robot: ps.Robot, rng: np.random.Generator) -> None:
    real = real_powercube(only("d", 6, 5e-3))
    q = rng.uniform(robot.lower, robot.upper) * 0.9
    pin.forwardKinematics(robot.model, robot.data, q)
    tip = pin.updateFramePlacement(robot.model, robot.data, robot.model.getFrameId("tip"))
    tool_axis = tip.rotation[:, 2]  # the DH z axis of frame 7, in the world
    np.testing.assert_allclose(real.position(q) - robot.position(q), 5e-3 * tool_axis, atol=1e-12)


def test_default_error_is_about_a_centimetre_at_the_tip(robot: ps.Robot) -> None:
    real = real_powercube()
    start = ellipse_start(robot)
    error = np.linalg.norm(model_error(robot, real, start[None]))
    assert 5e-3 < error < 20e-3
    assert real.identity != robot.identity
    np.testing.assert_array_equal(real.lower, robot.lower)  # same encoder limits
    np.testing.assert_array_equal(real.upper, robot.upper)


def test_scaled_errors_scale_the_tip_error_to_first_order(robot: ps.Robot) -> None:
    start = ellipse_start(robot)
    small = np.linalg.norm(
        model_error(robot, real_powercube(DEFAULT_KINEMATIC_ERROR.scaled(0.1)), start[None])
    )
    full = np.linalg.norm(model_error(robot, real_powercube(), start[None]))
    assert small == pytest.approx(0.1 * full, rel=0.02)


def test_error_reports_in_millimetres_and_degrees() -> None:
    report = DEFAULT_KINEMATIC_ERROR.to_json()
    assert report["d_mm"] == pytest.approx([2.0, 0.0, -3.0, 0.0, 2.0, 0.0, 5.0])
    assert report["joint_offset_deg"] == pytest.approx([0.3, -0.5, 0.4, 0.5, -0.3, 0.4, 0.0])


def test_bad_errors_say_what_is_wrong() -> None:
    with pytest.raises(ps.InvalidInputError, match="a needs 7 finite values"):
        KinematicError(d=(0.0,) * 7, a=(0.0,) * 6, alpha=(0.0,) * 7, joint_offset=(0.0,) * 7)
    with pytest.raises(ps.InvalidInputError, match="joint_offset needs 7 finite values"):
        KinematicError(d=(0.0,) * 7, a=(0.0,) * 7, alpha=(0.0,) * 7, joint_offset=(0.0,) * 6 + (math.nan,))
    with pytest.raises(ps.InvalidInputError, match="scale of the kinematic error must be >= 0"):
        DEFAULT_KINEMATIC_ERROR.scaled(-1.0)
    with pytest.raises(ps.InvalidInputError, match="has 3 rows, the DH table 7"):
        perturbed_robot(POWERCUBE_DH, KinematicError.zero(3))
