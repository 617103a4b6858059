"""Table III: time per operating point of the quadratic-cost SNAC against the minimum-norm peers, in tiers.

Each law runs in each tier it can run in, in the same run: the numpy tier
(SNAC's numpy kernel; LAPACK through scipy for the pseudoinverses) and the
compiled tier (the C kernel: SNAC, the minimum-norm step by a 3 x N SVD and by
the Cholesky of J J^T, damped least squares); the QP through qpsolvers is its
own tier. Each method twice: the control law given (x, J) precomputed for the
point (``control_law``), and the full step (``step``: input checks, one
Pinocchio pass, the law). The paper: critic 32.5 us vs pseudoinverse 41 us
(ratio 0.79).
"""

from __future__ import annotations

import pytest

from operating_points import POINT_BENCHMARK, Method, tiered, time_method

pytestmark = pytest.mark.benchmark(group="table3-minimum-norm", **POINT_BENCHMARK)

METHODS: list[Method] = tiered(
    ("snac", "snac", ()),
    ("minimum-norm-svd", "minimum-norm", (("method", "svd"),)),
    ("minimum-norm-cholesky", "minimum-norm", (("method", "cholesky"),)),
    ("damped-least-squares", "damped-least-squares", ()),
)


@pytest.mark.parametrize("way", ["law", "step"])
@pytest.mark.parametrize("method", METHODS, ids=lambda m: m.id)
def test_table3(benchmark, method, way, robot, quadratic, points) -> None:
    time_method(benchmark, method, way, robot, quadratic, points)
