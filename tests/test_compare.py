"""``python -m powercube_snac.compare``: tables, the SPEC section 8 JSON, plots, bad names, URDF arms."""

from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.compare import main
from powercube_snac.comparison.tuning import load_tuned
from powercube_snac.controllers import controller_class, default_controllers
from powercube_snac.robots.examples import EXAMPLE_ROBOTS, example_robot, example_robot_data_path
from powercube_snac.robots.workspace import workspace_box

#: The controllers of a position comparison (the peers join only the pose task's).
CONTROLLER_NAMES = default_controllers()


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
                "--markdown",
                str(out / "markdown"),
            ]
        )
    assert status == 0
    return json.loads((out / "results.json").read_text()), out / "plots", buffer.getvalue()


def test_json_follows_spec_section_8(quick_run: tuple[dict, Path, str], spec_metrics: frozenset[str]) -> None:
    document, _, _ = quick_run
    assert document["robot"] == "powercube"
    rows = document["results"]
    experiments = {"fixed-target", "random-targets", "ellipse", "ellipse-starts"}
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
        assert spec_metrics <= set(row["metrics"])
        m = row["metrics"]
        assert len(m["joint_min_rad"]) == len(m["joint_max_rad"]) == 7
        assert isinstance(m["limit_violations"], int)
        # The optimal reference row is not a controller: it has no step time.
        assert (m["step_us_median"] is None) == (row["controller"] == "optimal")
        if row["experiment"] in ("ellipse", "ellipse-starts", "stereo-ellipse", "tracking"):
            assert m["steps_to_0.1mm_median"] is None and m["tracking_error_mm_max"] is not None
        else:
            assert m["tracking_error_mm_max"] is None and m["error_after_10_steps_mm_median"] is not None


def test_baselines_have_paper_and_tuned_rows(quick_run: tuple[dict, Path, str]) -> None:
    document, _, text = quick_run
    rows = document["results"]
    for row in rows:
        if row["controller"] == "optimal":
            assert "settings" not in row  # a reference, not a setting of a controller
            continue
        assert row["settings"] in ("paper", "tuned") and row["params"]
        if row["settings"] == "paper" and row["controller"] not in ("snac", "snac-paper", "snac-online"):
            assert row["params"]["gain"] == ps.paper.K_QUADRATIC
    tuned = {(r["experiment"], r["cost"], r["controller"]) for r in rows if r.get("settings") == "tuned"}
    # Every baseline of the positioning and ellipse experiments, never the SNAC or the stereo loop.
    assert tuned == {
        (e, c, n)
        for e in ("fixed-target", "random-targets", "ellipse", "ellipse-starts")
        for c in ("quadratic", "joint-limit")
        for n in ("minimum-norm", "damped-least-squares", "nullspace-gradient", "weighted-least-norm", "qp")
    }
    assert "minimum-norm [tuned]" in text and document["settings"]["tuned"]


def test_tables_name_the_paper(quick_run: tuple[dict, Path, str]) -> None:
    _, _, text = quick_run
    for title in ("== fixed-target ==", "== random-targets ==", "== ellipse ==", "== ellipse-starts =="):
        assert title in text
    assert "reached: within 10% of the paper's value" in text
    assert "paper" in text and "snac" in text and "weighted-least-norm" in text


def _text_cells(text: str, experiment: str) -> list[list[str]]:
    """The cells of one printed table (columns are padded with two spaces or more)."""
    lines = text.split(f"== {experiment} ==\n", 1)[1].splitlines()
    rule = next(i for i, line in enumerate(lines) if line.startswith("---"))
    rows = []
    for line in lines[rule + 1 :]:
        if not line.strip() or line.startswith(" "):
            break
        rows.append(re.split(r"\s{2,}", line.strip()))
    return rows


def _markdown_cells(markdown: str) -> list[list[str]]:
    rows = [line for line in markdown.splitlines() if line.startswith("| ")][1:]  # without the header
    return [[cell.strip() for cell in row.strip("| ").split(" | ")] for row in rows]


def test_markdown_tables_are_the_printed_tables(quick_run: tuple[dict, Path, str], tmp_path: Path) -> None:
    """--markdown writes the printed tables' cells; --from-json writes the same files from the JSON."""
    document, plots, text = quick_run
    written = plots.parent / "markdown"
    experiments = list(dict.fromkeys(row["experiment"] for row in document["results"]))
    assert {p.stem for p in written.iterdir()} == {*experiments, "PAPER", "COSTS", "RATIOS", "OPTIMUM"}
    for experiment in experiments:
        markdown = (written / f"{experiment}.md").read_text()
        assert _markdown_cells(markdown) == _text_cells(text, experiment), experiment
    assert main(["--from-json", str(plots.parent / "results.json"), "--markdown", str(tmp_path)]) == 0
    for path in written.iterdir():
        assert (tmp_path / path.name).read_text() == path.read_text()
    paper = (written / "PAPER.md").read_text()
    assert "| fixed-target | quadratic | snac | steps to 0.1 mm (median) | 20 |" in paper


def test_from_json_refuses_what_is_not_a_compare_document(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bad = tmp_path / "bench.json"
    bad.write_text('{"benchmarks": []}')
    assert main(["--from-json", str(bad)]) == 2
    err = capsys.readouterr().err
    assert "compare JSON file" in err and "has no 'results' list" in err and "compare --json FILE" in err


def test_plots_are_written(quick_run: tuple[dict, Path, str]) -> None:
    _, plots, _ = quick_run
    names = {p.name for p in plots.iterdir()}
    assert {
        "fixed-target_quadratic.png",
        "ellipse_joint-limit.png",
        "theta4_ellipse.png",
        "step_time.png",
    } <= names
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in plots.iterdir())


def test_unknown_names_list_the_valid_ones(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--controllers", "jacobian-transpose"])
    err = capsys.readouterr().err
    assert "invalid choice: 'jacobian-transpose'" in err and "minimum-norm" in err
    with pytest.raises(SystemExit):
        main(["--experiments", "circle"])
    assert "fixed-target" in capsys.readouterr().err


# -- other robots, through --urdf ----------------------------------------

TINY = {"targets": 300, "pool": 300, "held_out": 50, "targets_per_pass": 100, "progress": False}
SHORT = ["--runs", "2", "--steps", "25", "--ellipse-starts", "2", "--no-progress"]


def urdf(name: str) -> list[str]:
    path, tip = EXAMPLE_ROBOTS[name]
    return ["--urdf", str(example_robot_data_path(path)), "--tip", tip]


@pytest.fixture(scope="module")
def panda_critics(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    robot, folder = example_robot("panda"), tmp_path_factory.mktemp("critics")
    return {
        cost: ps.train(robot, cost, seed=0, **TINY).save(folder / f"{cost}.npz")
        for cost in ("quadratic", "joint-limit")
    }


def test_every_experiment_and_controller_on_the_panda(
    panda_critics: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "panda.json"
    critics = ["--critic", str(panda_critics["quadratic"]), "--critic", str(panda_critics["joint-limit"])]
    assert main([*urdf("panda"), *critics, *SHORT, "--json", str(out)]) == 0
    assert "robot panda" in capsys.readouterr().out
    document = json.loads(out.read_text())
    assert document["robot"] == "panda"
    runs = {(r["experiment"], r["cost"], r["controller"]) for r in document["results"]}
    # The optimum of the integral cost is a reference row of the positioning experiments.
    references = {run for run in runs if run[2] == "optimal"}
    assert references == {
        (e, c, "optimal") for e in ("fixed-target", "random-targets") for c in ("quadratic", "joint-limit")
    }
    runs -= references
    # snac-online learns from the stereo loop's measurements, which only the PowerCube has;
    # snac-paper differs from snac only for the shipped joint-limit critic (its overshoot guard).
    assert runs == {
        (e, c, k)
        for e in ("fixed-target", "random-targets", "ellipse", "ellipse-starts", "tracking")
        for c in ("quadratic", "joint-limit")
        for k in CONTROLLER_NAMES
        if not controller_class(k).learns_online and k != "snac-paper"
    }
    assert any("stereo-ellipse" in reason for reason in document["skipped"])
    assert any("snac-paper is the same controller as snac" in reason for reason in document["skipped"])
    critic = ps.SNAC.load(panda_critics["quadratic"], example_robot("panda")).critic
    np.testing.assert_allclose(document["settings"]["box"], [critic.lower, critic.upper])
    tuned = load_tuned(example_robot("panda"))
    tuned_rows = {
        (r["experiment"], r["cost"], r["controller"])
        for r in document["results"]
        if r.get("settings") == "tuned"
    }
    assert tuned_rows and tuned_rows == set(tuned) & runs
    for result in document["results"]:
        metrics = result["metrics"]
        assert len(metrics["joint_min_rad"]) == 7
        # The Panda's own tuned file (by its name, checked by its identity) gives the tuned rows.
        key = (result["experiment"], result["cost"], result["controller"])
        if result.get("settings") == "tuned":
            assert {k: result["params"][k] for k in tuned[key]} == tuned[key]
        else:
            assert result.get("settings") in ("paper", None)
        if result["experiment"] in ("ellipse", "ellipse-starts"):
            # A fitted ellipse inside the box, tracked by every controller at its paper gains from one
            # or more starts (a tuned row's gains minimise the integral cost on the tuning starts: under
            # the joint-limit cost the limit-unaware ones are driven so low that they barely track).
            assert metrics["tracking_error_mm_max"] is not None
            assert metrics["success_rate"] > 0.5 or result["settings"] == "tuned"
        elif result["experiment"] == "tracking":
            # Paths drawn in the critic's box (in reach of the Panda), one start each.
            assert metrics["paths"] == 2 and metrics["tracking_error_mm_max"] is not None
        else:
            assert metrics["error_after_10_steps_mm_median"] is not None
    baseline = [r for r in document["results"] if r["controller"] == "minimum-norm"]
    assert all(r["metrics"]["critic_clamped_steps"] == 0 for r in baseline)


@pytest.mark.slow
def test_trains_on_the_fly_in_the_sampled_box(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "ur5.json"
    argv = [*urdf("ur5"), "--train-targets", "300", "--costs", "quadratic", "--json", str(out), *SHORT]
    assert main([*argv, "--experiments", "fixed-target", "ellipse", "--controllers", "snac", "qp"]) == 0
    document = json.loads(out.read_text())
    box = workspace_box(example_robot("ur5"), seed=0)
    np.testing.assert_allclose(document["settings"]["box"], [box[0], box[1]])
    # Besides the two controllers: the optimum's reference row of the fixed-target runs.
    assert {(r["experiment"], r["controller"]) for r in document["results"]} == {
        ("fixed-target", "snac"),
        ("fixed-target", "qp"),
        ("fixed-target", "optimal"),
        ("ellipse", "snac"),
        ("ellipse", "qp"),
    }
    snac_runs = [r for r in document["results"] if r["controller"] == "snac"]
    assert all(r["metrics"]["runs"] >= 1 for r in snac_runs)


def test_each_experiment_gets_a_fresh_critic(panda_critics: dict[str, Path], tmp_path: Path) -> None:
    out = tmp_path / "panda.json"
    argv = [*urdf("panda"), "--critic", str(panda_critics["quadratic"]), "--costs", "quadratic"]
    argv += ["--controllers", "snac", "--json", str(out), *SHORT]
    assert main(argv) == 0
    results = json.loads(out.read_text())["results"]
    # The ellipse stays inside the box: a counter carried over from the positioning runs would show.
    ellipse = next(r for r in results if r["experiment"] == "ellipse")
    assert ellipse["metrics"]["critic_clamped_steps"] == 0


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        ([*urdf("ur5"), "--critic", "{quadratic}"], "trained for robot 'panda'"),
        ([*urdf("panda"), "--critic", "{quadratic}", "--critic", "{quadratic}"], "two --critic files for"),
        ([*urdf("panda"), "--train-targets", "0"], "--train-targets must be a positive integer, got 0"),
        ([*urdf("panda"), "--critic", "missing.npz"], "critic file missing.npz: no such file"),
        (["--urdf", "x.urdf"], "--urdf needs --tip FRAME"),
        ([*urdf("panda")[:3], "panda_link3"], "the chain has 3 joints; a 3-D position task needs at least 4"),
    ],
)
def test_bad_input_exits_with_a_message(
    argv: list[str], message: str, panda_critics: dict[str, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    argv = [a.format(**panda_critics) if a.startswith("{") else a for a in argv]
    assert main([*argv, *SHORT]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and message in err


def test_critics_of_different_boxes_are_refused(
    panda_critics: dict[str, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    other = ps.train(example_robot("panda"), "joint-limit", cube=([0.3, -0.2, 0.2], [0.6, 0.2, 0.45]), **TINY)
    path = other.save(tmp_path / "other.npz")
    argv = [*urdf("panda"), "--critic", str(panda_critics["quadratic"]), "--critic", str(path), *SHORT]
    assert main(argv) == 2
    assert "cover different boxes" in capsys.readouterr().err


def test_ellipse_starts_must_be_positive(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["--ellipse-starts", "0", "--no-progress"])
    assert "argument --ellipse-starts: must be a positive integer, got '0'" in capsys.readouterr().err


def test_the_on_the_fly_budget_is_the_critic_kinds_unless_given() -> None:
    """Without --train-targets a zone critic gets 50 000 targets, a fitted rpc critic its fit's default."""
    from powercube_snac.commands.compare import ZONE_TRAIN_TARGETS, _budget
    from powercube_snac.tasks import as_task

    assert ZONE_TRAIN_TARGETS == 50_000
    assert _budget(None, as_task("position")) == ZONE_TRAIN_TARGETS
    assert _budget(None, as_task("pose")) is None  # ps.train's rpc default: 2000 configurations
    assert _budget(300, as_task("pose")) == 300 and _budget(300, as_task("position")) == 300
