"""The figures docs/benchmark.md reads off the committed every-arm run, asserted from its JSON.

``docs/results/benchmark-every-arm.json`` is written by the command on that page; its
tables are generated from it when the docs are built. The page's reading counts
groups (arm x task x cost with a SNAC row) where SNAC has the lowest cost / optimum
and where it reaches as many targets as the best other row: this test recounts them,
so a rerun that changes them fails here until the page says the new counts.
"""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path

import pytest

from powercube_snac.benchmarking import load_json, markdown

RUN = load_json(Path(__file__).resolve().parents[1] / "docs" / "results" / "benchmark-every-arm.json")
#: The SNAC family's rows; every other row is "another controller" of its group.
SNAC_FAMILY = ("snac", "snac-paper")


def _groups() -> dict[tuple[str, str, str], list[dict]]:
    groups: dict[tuple[str, str, str], list[dict]] = defaultdict(list)
    for cell in RUN["cells"]:
        groups[cell["robot"], cell["task"], cell["cost"]].append(cell)
    return {key: cells for key, cells in groups.items() if any(c["controller"] == "snac" for c in cells)}


def _ratio(cell: dict) -> float | None:
    return cell["metrics"].get("cost_ratio_to_optimal_median")


def test_every_shipped_arm_is_in_the_run_with_both_tasks_where_redundant() -> None:
    arms = {arm["name"] for arm in RUN["arms"]}
    assert arms == {"powercube", "panda", "ur5", "talos", "tiago", "xarm7", "z1", "so101"}
    assert len(_groups()) == 26  # 8 arms x 2 costs on position, 5 of them redundant for the pose
    assert markdown(RUN).count("| snac |") == 26


def test_the_pages_counts_of_where_snac_wins_and_loses() -> None:
    lowest_cost = reach_as_often = 0
    pose_ratios = []
    for (_, task, _), cells in _groups().items():
        snac = next(c for c in cells if c["controller"] == "snac")
        others = [c for c in cells if c["controller"] not in SNAC_FAMILY]
        finite = [r for r in map(_ratio, others) if r is not None]
        lowest_cost += _ratio(snac) is not None and _ratio(snac) <= min(finite)
        reach_as_often += snac["metrics"]["success_rate"] >= max(c["metrics"]["success_rate"] for c in others)
        if task == "pose":
            pose_ratios.append(_ratio(snac))
    assert (lowest_cost, reach_as_often) == (15, 1)
    assert (round(min(pose_ratios), 3), round(max(pose_ratios), 3)) == (1.029, 1.067)


@pytest.mark.parametrize("field", ["settings", "arms", "cells", "skipped"])
def test_the_run_is_the_documented_command(field: str) -> None:
    assert RUN[field]  # the committed file is a whole run, not a stub
    assert (
        RUN["settings"]["targets"],
        RUN["settings"]["optimal_targets"],
        RUN["settings"]["tuning_runs"],
    ) == (50, 5, 3)
