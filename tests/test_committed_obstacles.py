"""The figures docs/obstacles.md reads off the committed scene-family and self-collision runs.

``docs/results/compare-scene-family.json`` and ``compare-self-collision.json`` are written by
the commands on that page; their tables are generated from them when the docs are built.
The page counts collisions and the share of scenes kept clear and within 12 mm per
controller: this test recounts them, so a rerun that moves one fails here until the page
says the new figure.
"""

from __future__ import annotations

from pathlib import Path

import pytest

from powercube_snac.comparison.markdown import load_compare_json

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"


def _rows(name: str, experiment: str) -> dict[tuple[str, str], dict]:
    run = load_compare_json(RESULTS / f"compare-{name}.json")
    rows = [r for r in run["results"] if r["experiment"] == experiment]
    return {(r["cost"], r["controller"]): r["metrics"] for r in rows}


SCENES = _rows("scene-family", "scene-family")
SELF = _rows("self-collision", "self-collision")


@pytest.mark.parametrize(
    ("controller", "collisions"),
    [
        ("minimum-norm", 50),
        ("damped-least-squares", 50),
        ("qp", 49),
        ("pink", 49),
        ("mink", 49),
        ("weighted-least-norm", 44),
        ("nullspace-gradient", 40),
        ("snac", 45),
    ],
)
def test_without_a_clearance_term_every_controller_collides(controller: str, collisions: int) -> None:
    assert SCENES["joint-limit", controller]["scenes"] == 50
    assert SCENES["joint-limit", controller]["collision_runs"] == collisions


@pytest.mark.parametrize(
    ("controller", "within"),
    [
        ("pink", 0.86),
        ("mink", 0.86),
        ("qp", 0.84),
        ("nullspace-gradient", 0.78),
        ("weighted-least-norm", 0.68),
        ("snac", 0.68),
    ],
)
def test_the_clearance_aware_keep_every_scene_clear_and_track_as_the_page_says(
    controller: str, within: float
) -> None:
    metrics = SCENES["clearance", controller]
    assert metrics["collision_runs"] == 0
    assert metrics["scenes_tracked"] == pytest.approx(within)


def test_self_collision_as_the_page_says() -> None:
    for controller in ("minimum-norm", "damped-least-squares", "qp", "pink", "mink"):
        assert SELF["joint-limit", controller]["collision_runs"] == 20
    for controller in ("nullspace-gradient", "weighted-least-norm", "snac"):
        assert SELF["joint-limit", controller]["collision_runs"] == 1
    aware = {c: m for (cost, c), m in SELF.items() if cost == "clearance" and m["collision_runs"] == 0}
    assert set(aware) == {"nullspace-gradient", "weighted-least-norm", "qp", "pink", "mink", "snac"}
    within = {c: m["scenes_tracked"] for c, m in aware.items()}
    assert within.pop("snac") == pytest.approx(0.95) and set(within.values()) == {1.0}


@pytest.mark.parametrize("cost", ["joint-limit", "clearance"])
def test_only_minimum_norm_and_dls_leave_the_bounds(cost: str) -> None:
    leaving = {c for (k, c), m in SCENES.items() if k == cost and m["limit_violations"] > 0}
    assert leaving == {"minimum-norm", "damped-least-squares"}
