"""The frozen-vs-online study CLI behind the README's Section VII figures."""

from __future__ import annotations

import pytest

from powercube_snac.commands.stereo_study import main


def test_prints_one_line_per_seed_and_the_range(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--costs", "quadratic", "--seeds", "0", "1"]) == 0
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 3
    assert lines[0].startswith("quadratic   seed 0: frozen max") and "reduction" in lines[0]
    assert lines[2].startswith("quadratic: rms reduction") and lines[2].endswith("over 2 seeds")


def test_laps_are_reported(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--costs", "joint-limit", "--seeds", "0", "--cycles", "2", "--prediction", "corrected"]) == 0
    first = capsys.readouterr().out.splitlines()[0]
    assert first.count("/") == 1  # two laps


def test_bad_settings_are_reported(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["--costs", "quadratic", "--seeds", "0", "--error-scale", "-1"]) == 2
    assert "scale of the kinematic error must be >= 0" in capsys.readouterr().err
