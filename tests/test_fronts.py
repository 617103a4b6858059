"""Trade-off fronts: the dominance rule, the integrals, and the command end to end (slow)."""

from __future__ import annotations

import itertools
import json
from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.commands.fronts import main
from powercube_snac.comparison.fronts import FrontPoint, integrals, mark_front, twenty_steps_r_gain
from powercube_snac.controllers import make_controller
from powercube_snac.experiments import random_targets


def _point(
    name: str, error: float, motion: float, steps: float | None = None, value: float = 1.0, **kind: bool
) -> FrontPoint:
    return FrontPoint(name, "gain", value, error, motion, steps, False, **kind)


def test_front_keeps_exactly_the_undominated_points() -> None:
    points = mark_front(
        [_point("a", 1.0, 3.0), _point("a", 2.0, 2.0), _point("b", 3.0, 1.0), _point("b", 2.5, 2.5)]
    )
    assert [p.on_front for p in points] == [True, True, True, False]


def test_twenty_steps_r_gain_uses_the_ten_percent_rule() -> None:
    points = [
        _point("snac (retrained)", 1, 1, steps=18, value=0.25, retrained=True),
        _point("snac (retrained)", 1, 1, steps=22, value=0.5, retrained=True),
        _point("snac (retrained)", 1, 1, steps=23, value=1.0, retrained=True),
    ]
    assert twenty_steps_r_gain(points) == 0.5
    assert twenty_steps_r_gain(points[2:]) is None
    # Only retrained critics count: a gain sweep that reaches 20 steps is not an R_gain.
    assert twenty_steps_r_gain([_point("snac", 1, 1, steps=18, value=0.25)]) is None


def test_integrals_are_the_realised_sums(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    result = random_targets(make_controller("minimum-norm", robot, quadratic), quadratic, runs=3, steps=30)
    error, motion = integrals(result)
    t = result.trajectories[0]
    assert len(t.dq) == 30
    expected_error = np.mean([np.sum(r.error_norm[:30] ** 2) for r in result.trajectories])
    expected_motion = np.mean([np.sum(np.diff(r.q, axis=0) ** 2) for r in result.trajectories])
    assert error == pytest.approx(expected_error) and motion == pytest.approx(expected_motion)
    # And the cost is their sum under Q = R = I, halved.
    assert np.mean([r.cost for r in result.trajectories]) == pytest.approx(0.5 * (error + motion))


@pytest.mark.slow
def test_command_writes_fronts_and_reading(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    argv = ["--runs", "4", "--train-targets", "2000", "--r-gains", "0.5", "2", "--plot", str(tmp_path)]
    assert (
        main([*argv, "--json", str(tmp_path / "fronts.json"), "--controllers", "snac", "minimum-norm"]) == 0
    )
    assert (tmp_path / "fronts.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    document = json.loads((tmp_path / "fronts.json").read_text())
    points = document["points"]
    assert {p["controller"] for p in points} == {"snac", "snac (retrained)", "minimum-norm"}
    assert sum(p["paper_setting"] for p in points) == 2  # the shipped SNAC and minimum norm at K = 0.5
    # A larger K moves faster: less task error, more motion, along minimum norm's curve.
    mn = sorted((p for p in points if p["controller"] == "minimum-norm"), key=lambda p: p["value"])
    assert all(a["error_integral"] > b["error_integral"] for a, b in itertools.pairwise(mn))
    assert all(a["motion_integral"] < b["motion_integral"] for a, b in itertools.pairwise(mn))
    # A larger R_gain makes the retrained SNAC move less.
    snac = sorted((p for p in points if p["controller"] == "snac (retrained)"), key=lambda p: p["value"])
    assert snac[0]["motion_integral"] > snac[1]["motion_integral"]
    assert document["reading"] and "front" in capsys.readouterr().out
