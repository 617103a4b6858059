"""The rpc critic's law (``Kernel.rpc_law``) in the compiled kernel against its numpy twin.

As for the other laws (tests/test_kernel_laws_pose.py): the same steps to
rounding on seeded inputs (random and the PowerCube's pose Jacobians, both R
conventions, up to the heap path's many joints), and the same decisions:
the blocked joints (a joint at a hardware limit whose step points past it) are
the same and their steps exactly 0. The numpy twin is the law ``RpcCritic``
had before it moved into the kernels, bit for bit (its steps are the
critic's :meth:`~powercube_snac.critic_rpc.RpcCritic.step`).
"""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac import kernels
from powercube_snac.controllers.shipped import pretrained_path
from powercube_snac.critic_rpc import RpcCritic
from powercube_snac.kernels import numpy_rpc
from powercube_snac.tasks import pose_targets
from test_kernel_laws import EPS, compiled_only, relative_error


def tolerance(
    coefficients: np.ndarray, J: np.ndarray, inverse_R: np.ndarray, e: np.ndarray, dq: np.ndarray
) -> float:
    """Rounding of the law, relative to ``|dq|``: 1e-12, or more where the polynomial's terms cancel.

    Clenshaw's recurrence in X = 2 M / s - I (``|X| <= 1``) errs by about
    ``d eps sum_k |c_k| |e|`` in lambda; dq = (R^-1 J^T) lambda carries it times
    ``|J R^-1|``. The bound is 100 times that over ``|dq|`` (the largest zone's
    ``sum |c_k|``), at least 1e-12 as for the other laws.
    """
    terms = coefficients.shape[1] * float(np.abs(coefficients).sum(axis=1).max())
    scale = terms * float(np.linalg.norm(e)) * float(np.linalg.norm(J * inverse_R, 2))
    return max(1e-12, 100 * EPS * scale / max(float(np.linalg.norm(dq)), 1e-300))


@pytest.fixture(scope="module")
def shipped() -> RpcCritic:
    return RpcCritic.load(pretrained_path("quadratic", "powercube", "pose"))


def _at_limits(robot: ps.Robot, rng: np.random.Generator) -> np.ndarray:
    """A configuration with about a third of its joints exactly at a hardware limit."""
    q = rng.uniform(robot.lower, robot.upper)
    at = rng.random(robot.nq) < 0.3
    return np.where(at, np.where(rng.random(robot.nq) < 0.5, robot.lower, robot.upper), q)


@compiled_only
def test_rpc_law_agrees_and_blocks_alike_on_the_powercube(robot: ps.Robot, shipped: RpcCritic) -> None:
    compiled = kernels.make_kernel("compiled")
    law = shipped.snac_law(robot, compiled)
    rng = np.random.default_rng(71)
    bounds = np.array([robot.lower + 1e-9, robot.upper - 1e-9])
    blocked_seen = 0
    for k in range(400):
        q = _at_limits(robot, rng)
        _, J = robot.pose_kinematics(q)
        x = np.r_[robot.position(q), 0.0, 0.0, 0.0]
        x_d = x + rng.normal(scale=10.0 ** rng.uniform(-4, -0.5), size=6)
        R, inverse = rng.uniform(1.0, 30.0, robot.nq), k % 2 == 0
        args = (shipped.kernel_params, shipped.coefficients, bounds, q, x, x_d, J, R, inverse)
        (dq, clamped), (ref, _) = compiled.rpc_law(*args), numpy_rpc.rpc_law(*args)
        assert clamped is False
        assert np.array_equal(dq == 0.0, ref == 0.0)
        assert relative_error(dq, ref) <= tolerance(
            shipped.coefficients, J, R if inverse else 1 / R, x_d - x, ref
        )
        assert np.array_equal(law(q, x, x_d, J, R, inverse)[0], dq)
        free = shipped.step(J, R if inverse else 1.0 / R, x_d - x)
        blocked_seen += not np.array_equal(ref, free)
    assert 0.3 * 400 < blocked_seen < 0.9 * 400


@compiled_only
@pytest.mark.parametrize(("m", "nq"), [(6, 6), (6, 12), (6, 70), (3, 7)])
def test_rpc_law_agrees_for_any_task_dimension_and_joint_count(m: int, nq: int) -> None:
    compiled = kernels.make_kernel("compiled")
    rng = np.random.default_rng(10 * m + nq)
    coefficients = rng.normal(size=(4, 7))
    params = numpy_rpc.rpc_params(np.linspace(-3.0, 0.0, 4), 2.0 * nq, 2.0)
    bounds = np.array([np.full(nq, -1.0), np.full(nq, 1.0)])
    for k in range(100):
        q = rng.choice([-1.0, 0.0, 1.0], size=nq)
        J, x, x_d = rng.normal(size=(m, nq)), rng.normal(size=m), rng.normal(size=m)
        R, inverse = rng.uniform(1.0, 5.0, nq), k % 2 == 0
        args = (params, coefficients, bounds, q, x, x_d, J, R, inverse)
        (dq, clamped), (ref, _) = compiled.rpc_law(*args), numpy_rpc.rpc_law(*args)
        assert clamped is False
        assert np.array_equal(dq == 0.0, ref == 0.0)
        assert relative_error(dq, ref) <= tolerance(coefficients, J, R if inverse else 1 / R, x_d - x, ref)


@compiled_only
@pytest.mark.parametrize("cost", ["quadratic", "joint-limit"])
def test_the_compiled_rpc_snac_steps_as_the_numpy_one(cost: str, robot: ps.Robot) -> None:
    """Closed pose loops of the shipped rpc SNACs: both tiers' laws step alike on the same pose inputs.

    The inputs are ``PoseTask.kinematics``'s (each tier's own are those bit for
    bit, tests/test_kernel_pose.py), the configurations the numpy run's.
    """
    numpy_snac = ps.pretrained(cost, robot, task="pose", kernel="numpy")
    compiled = ps.pretrained(cost, robot, task="pose", kernel="compiled")
    assert compiled.kernel.name == "compiled"
    lower, upper = ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER
    starts = robot.sample_configurations(4, lower, upper, seed=73)
    task = ps.PoseTask()
    for q, goal in zip(starts, pose_targets(robot, 4, lower, upper, seed=74)):
        numpy_snac.reset()
        compiled.reset()
        for _ in range(30):
            x, J, x_d = task.kinematics(robot, q, task.check_target(goal))
            ref = numpy_snac.control_law(q, x, J, x_d)
            # R >= 1 in both costs (the quadratic's is 1, eq. 16's 1 + |dH/dtheta| or 1): R^-1 <= 1.
            bound = tolerance(numpy_snac.critic.coefficients, J, np.ones(robot.nq), x_d - x, ref)
            assert relative_error(compiled.control_law(q, x, J, x_d), ref) <= bound
            q = q + ref


@compiled_only
def test_rpc_law_refuses_bad_arguments(shipped: RpcCritic) -> None:
    compiled = kernels.make_kernel("compiled")
    params, c = shipped.kernel_params, shipped.coefficients
    q, x, J, R = np.zeros(7), np.zeros(6), np.ones((6, 7)), np.ones(7)
    bounds = np.ones((2, 7))
    with pytest.raises(ValueError, match="params must have length 5"):
        compiled.rpc_law(params[:4], c, bounds, q, x, x, J, R, True)
    with pytest.raises(ValueError, match=r"zones = params\[2\] \+ 1"):
        compiled.rpc_law(params, c[:3], bounds, q, x, x, J, R, True)
    with pytest.raises(ValueError, match="2 <= terms <= 33"):
        compiled.rpc_law(params, np.ones((len(c), 34)), bounds, q, x, x, J, R, True)
    with pytest.raises(ValueError, match="x must have length 1 to 6"):
        compiled.rpc_law(params, c, bounds, q, np.zeros(7), x, J, R, True)
    with pytest.raises(ValueError, match="J must have length 6"):
        compiled.rpc_law(params, c, bounds, q, x, x, J[:3], R, True)
    with pytest.raises(ValueError, match=r"bounds must have shape \(2, nq\)"):
        compiled.rpc_law(params, c, bounds[:, :3], q, x, x, J, R, True)
    with pytest.raises(ValueError, match="R must have length 7"):
        compiled.rpc_law(params, c, bounds, q, x, x, J, R[:3], True)
    nan_start = np.r_[np.nan, params[1:]]
    for kernel, message in ((compiled, "not a number"), (kernels.make_kernel("numpy"), "NaN")):
        with pytest.raises(ValueError, match=message):
            kernel.rpc_law(nan_start, c, bounds, q, x, x + 0.1, J, R, True)
