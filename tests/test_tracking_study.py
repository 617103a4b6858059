"""The issue-13 study prints its findings for the shipped joint-limit critic."""

from __future__ import annotations

import pytest

from powercube_snac.commands.tracking_study import main


def test_study_prints_growth_training_and_representation(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--paths", "3"]) == 0
    out = capsys.readouterr().out
    assert "without the overshoot guard: " in out and "with the overshoot guard: " in out
    assert "the guard shortened" in out and "along R^-1 J^T e" in out
    assert "passes per ball" in out and "Riccati linearisation" in out
    assert "iteration map" in out and "Same x, other theta" in out
