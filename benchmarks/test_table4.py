"""Table IV: time per operating point of the joint-limit SNAC against the joint-limit peers, in tiers.

The baselines are built with the joint-limit cost (theta_4 in (-1.25, 1.25),
eq. 20), as in the comparison; each in the numpy and the compiled tier (see
``test_table3``), the QP in its own; each method twice, the law given (x, J)
and the full step. The paper: critic 33.3 us vs pseudoinverse 44.4 us (ratio
0.75), against the gradient-projection (nullspace) method.

These controllers carry state from step to step (the growth rule's previous
|dH/dtheta|): it is reset once, then each point sees the state its
predecessor in the cycle left, as along a run.
"""

from __future__ import annotations

import pytest

from operating_points import POINT_BENCHMARK, Method, tiered, time_method

pytestmark = pytest.mark.benchmark(group="table4-joint-limit", **POINT_BENCHMARK)

METHODS: list[Method] = tiered(
    ("snac", "snac", ()),
    ("nullspace-gradient-svd", "nullspace-gradient", (("method", "svd"),)),
    ("nullspace-gradient-cholesky", "nullspace-gradient", (("method", "cholesky"),)),
    ("weighted-least-norm-svd", "weighted-least-norm", (("method", "svd"),)),
    ("weighted-least-norm-cholesky", "weighted-least-norm", (("method", "cholesky"),)),
)


@pytest.mark.parametrize("way", ["law", "step"])
@pytest.mark.parametrize("method", METHODS, ids=lambda m: m.id)
def test_table4(benchmark, method, way, robot, joint_limit, points) -> None:
    time_method(benchmark, method, way, robot, joint_limit, points)
