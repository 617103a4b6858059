"""Training throughput: random targets per second of ``train`` on a fixed small budget.

The paper's budget is 500 000 targets; 10 minutes for it needs about 850
targets/s. A small budget also pays the fixed costs of a run (the start pool,
the held-out residual before and after), so it underestimates the throughput
of a full run; time one with ``python -m powercube_snac.training --no-progress``.
"""

from __future__ import annotations

import pytest

import powercube_snac as ps
from powercube_snac.training.loop import train

pytestmark = pytest.mark.benchmark(group="training", disable_gc=False)


@pytest.mark.parametrize("targets", [2000, 20_000])
@pytest.mark.parametrize("cost", ["quadratic", "joint-limit"])
def test_training(benchmark, cost, targets) -> None:
    robot = ps.powercube()
    snac = benchmark.pedantic(
        train, args=(robot, cost), kwargs={"targets": targets, "seed": 0, "progress": False}, rounds=3
    )
    report = snac.critic.info["training"]
    median = benchmark.stats.stats.median
    benchmark.extra_info.update(
        {
            "method": "snac",
            "way": "training",
            "cost": cost,
            "targets": targets,
            "steps": report["steps"],
            "targets_per_s": targets / median,
            "steps_per_s": report["steps"] / median,
            "residual_after": report["residual_after"],
        }
    )
    assert report["episodes"] == targets
