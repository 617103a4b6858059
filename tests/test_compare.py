"""``python -m powercube_snac.compare``: tables, the SPEC section 8 JSON, plots, bad names."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from powercube_snac.compare import main

SPEC_METRICS = {
    "steps_to_0.1mm_median",
    "steps_to_0.1mm_max",
    "error_after_10_steps_mm_median",
    "success_rate",
    "tracking_error_mm_max",
    "tracking_error_mm_rms",
    "iterations_per_instant_mean",
    "joint_min_rad",
    "joint_max_rad",
    "limit_violations",
    "integral_cost",
    "step_us_median",
}


@pytest.fixture(scope="module")
def quick_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict, Path, str]:
    out = tmp_path_factory.mktemp("compare")
    import contextlib
    import io

    buffer = io.StringIO()
    with contextlib.redirect_stdout(buffer):
        status = main(
            [
                "--quick",
                "--runs",
                "3",
                "--steps",
                "30",
                "--no-progress",
                "--json",
                str(out / "results.json"),
                "--plots",
                str(out / "plots"),
            ]
        )
    assert status == 0
    return json.loads((out / "results.json").read_text()), out / "plots", buffer.getvalue()


def test_json_follows_spec_section_8(quick_run: tuple[dict, Path, str]) -> None:
    document, _, _ = quick_run
    assert document["robot"] == "powercube"
    rows = document["results"]
    experiments = {"fixed-target", "random-targets", "ellipse"}
    controllers = {
        "snac",
        "minimum-norm",
        "damped-least-squares",
        "nullspace-gradient",
        "weighted-least-norm",
        "qp",
    }
    assert {(r["experiment"], r["cost"], r["controller"]) for r in rows} >= {
        (e, c, n) for e in experiments for c in ("quadratic", "joint-limit") for n in controllers
    }
    for row in rows:
        assert SPEC_METRICS <= set(row["metrics"])
        m = row["metrics"]
        assert len(m["joint_min_rad"]) == len(m["joint_max_rad"]) == 7
        assert isinstance(m["limit_violations"], int) and m["step_us_median"] > 0
        if row["experiment"] in ("ellipse", "stereo-ellipse"):
            assert m["steps_to_0.1mm_median"] is None and m["tracking_error_mm_max"] is not None
        else:
            assert m["tracking_error_mm_max"] is None and m["error_after_10_steps_mm_median"] is not None


def test_tables_name_the_paper(quick_run: tuple[dict, Path, str]) -> None:
    _, _, text = quick_run
    for title in ("== fixed-target ==", "== random-targets ==", "== ellipse =="):
        assert title in text
    assert "paper" in text and "snac" in text and "weighted-least-norm" in text


def test_plots_are_written(quick_run: tuple[dict, Path, str]) -> None:
    _, plots, _ = quick_run
    names = {p.name for p in plots.iterdir()}
    assert {"fixed-target_quadratic.png", "ellipse_joint-limit.png", "theta4.png", "step_time.png"} <= names
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in plots.iterdir())


def test_unknown_names_list_the_valid_ones(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--controllers", "jacobian-transpose"])
    err = capsys.readouterr().err
    assert "invalid choice: 'jacobian-transpose'" in err and "minimum-norm" in err
    with pytest.raises(SystemExit):
        main(["--experiments", "circle"])
    assert "fixed-target" in capsys.readouterr().err
