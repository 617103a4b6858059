"""Table III: time per operating point of the quadratic-cost SNAC against the minimum-norm peers.

Each method twice: the control law given (x, J) precomputed for the point
(``control_law``), and the full step (``step``: input checks, one Pinocchio
pass, the law). The paper: critic 32.5 us vs pseudoinverse 41 us (ratio 0.79).
"""

from __future__ import annotations

import pytest

import powercube_snac as ps
from operating_points import POINT_BENCHMARK, describe, per_point
from powercube_snac.controllers import build_controller

pytestmark = pytest.mark.benchmark(group="table3-minimum-norm", **POINT_BENCHMARK)

#: Benchmark id -> controller name; minimum_norm is the SVD pseudoinverse of the paper.
METHODS = {
    "snac": "snac",
    "snac_numpy": "snac",
    "minimum_norm": "minimum-norm",
    "damped_least_squares": "damped-least-squares",
    "qp": "qp",
}


@pytest.mark.parametrize("way", ["law", "step"])
@pytest.mark.parametrize("method", list(METHODS))
def test_table3(benchmark, method, way, robot, quadratic, points) -> None:
    if method.startswith("snac"):
        # snac: the fastest built kernel; snac_numpy: the pure-numpy one (a build without a compiler).
        controller = ps.pretrained("quadratic", robot, kernel="numpy" if method == "snac_numpy" else "auto")
    else:
        controller = build_controller(METHODS[method], robot, quadratic)
    describe(
        benchmark, method, way, points, kernel=getattr(getattr(controller, "kernel", None), "name", None)
    )
    dq = benchmark(per_point(controller, points, way))
    assert dq.shape == (robot.nq,)
