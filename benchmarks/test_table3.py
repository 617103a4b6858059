"""Table III: time per operating point of the quadratic-cost SNAC against the minimum-norm peers.

Each method twice: the control law given (x, J) precomputed for the point
(``control_law``), and the full step (``step``: input checks, one Pinocchio
pass, the law). The paper: critic 32.5 us vs pseudoinverse 41 us (ratio 0.79).
"""

from __future__ import annotations

import pytest

from operating_points import POINT_BENCHMARK, time_method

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
    time_method(benchmark, method, METHODS[method], way, robot, quadratic, points)
