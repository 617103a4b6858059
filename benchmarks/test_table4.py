"""Table IV: time per operating point of the joint-limit SNAC against the joint-limit peers.

The baselines are built with the joint-limit cost (theta_4 in (-1.25, 1.25),
eq. 20), as in the comparison; each method twice, the law given (x, J) and the
full step. The paper: critic 33.3 us vs pseudoinverse 44.4 us (ratio 0.75),
against the gradient-projection (nullspace) method.

These controllers carry state from step to step (the growth rule's previous
|dH/dtheta|): it is reset once, then each point sees the state its
predecessor in the cycle left, as along a run.
"""

from __future__ import annotations

import pytest

from operating_points import POINT_BENCHMARK, time_method

pytestmark = pytest.mark.benchmark(group="table4-joint-limit", **POINT_BENCHMARK)

#: Benchmark id -> controller name; nullspace_gradient is the paper's pseudoinverse peer.
METHODS = {
    "snac": "snac",
    "snac_numpy": "snac",
    "nullspace_gradient": "nullspace-gradient",
    "weighted_least_norm": "weighted-least-norm",
    "qp": "qp",
}


@pytest.mark.parametrize("way", ["law", "step"])
@pytest.mark.parametrize("method", list(METHODS))
def test_table4(benchmark, method, way, robot, joint_limit, points) -> None:
    time_method(benchmark, method, METHODS[method], way, robot, joint_limit, points)
