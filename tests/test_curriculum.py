"""The curriculum in numbers: targets per ball and the share reaching epsilon_e add up to the report."""

from __future__ import annotations

import itertools

import pytest

import powercube_snac as ps
from powercube_snac.commands.curriculum import curriculum, describe, main

TINY = {"targets": 600, "pool": 300, "held_out": 50, "targets_per_pass": 100, "progress": False}


def test_balls_add_up_to_the_report(robot: ps.Robot) -> None:
    report = ps.train(robot, "quadratic", seed=1, **TINY).critic.info["training"]
    balls = curriculum(report)
    assert [b.zone for b in balls] == sorted(b.zone for b in balls) and balls[0].zone == 1
    assert sum(b.targets for b in balls) == report["episodes"] == 600
    reached = sum(b.reached * b.targets for b in balls) / report["episodes"]
    assert reached == pytest.approx(report["reached"], abs=1e-12)
    assert balls[-1].left_by == "last" and all(b.left_by in ("residual", "cap") for b in balls[:-1])
    assert all(b1.radius < b2.radius for b1, b2 in itertools.pairwise(balls))
    assert "targets" in describe("quadratic", report)


def test_shipped_critics_are_disclosed(capsys: pytest.CaptureFixture[str]) -> None:
    assert main([]) == 0
    out = capsys.readouterr().out
    assert out.count("500000 targets") == 2 and "reached epsilon_e = 0.5 mm" in out
