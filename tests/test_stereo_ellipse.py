"""The Section VII experiment in simulation: stereo feedback, a mis-modelled arm, online adaptation."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.comparison.run import run_comparison
from powercube_snac.controllers.online import OnlineSNAC
from powercube_snac.experiments import EXPERIMENTS, ExperimentResult, Settings, ellipse
from powercube_snac.experiments.stereo import StereoSetup, StereoTrajectory, stereo_ellipse
from powercube_snac.robots.real_arm import KinematicError
from powercube_snac.vision import PinholeCamera, StereoRig, default_rig

COSTS = ("quadratic", "joint-limit")


@pytest.fixture(scope="module")
def costs(robot: ps.Robot) -> dict[str, ps.Cost]:
    from powercube_snac.experiments import paper_setup

    return {name: paper_setup().cost(robot, name) for name in COSTS}


def frozen(name: str, robot: ps.Robot) -> ps.SNAC:
    return ps.pretrained(name, robot)


def online(name: str, robot: ps.Robot) -> OnlineSNAC:
    return OnlineSNAC.from_snac(ps.pretrained(name, robot))


@pytest.mark.parametrize("cost", COSTS)
def test_a_perfect_rig_and_an_exact_arm_reproduce_the_simulation(
    robot: ps.Robot, costs: dict[str, ps.Cost], cost: str
) -> None:
    exact = StereoSetup(rig=default_rig(noise_px=0.0, quantize=False), kinematic_error=KinematicError.zero(7))
    seen = stereo_ellipse(frozen(cost, robot), costs[cost], setup=exact)
    simulated = ellipse(frozen(cost, robot), costs[cost])
    np.testing.assert_allclose(seen.trajectories[0].q, simulated.trajectories[0].q, atol=1e-9)
    assert seen.metrics.tracking_error_mm_rms == pytest.approx(
        simulated.metrics.tracking_error_mm_rms, abs=1e-6
    )
    assert seen.metrics.iterations_per_instant_mean == simulated.metrics.iterations_per_instant_mean
    assert seen.metrics.vision_error_mm_rms < 1e-6 and seen.metrics.model_error_mm_max < 1e-6


@pytest.mark.parametrize("cost", COSTS)
def test_model_error_degrades_the_frozen_critic(
    robot: ps.Robot, costs: dict[str, ps.Cost], cost: str
) -> None:
    """Section VII: the real-robot error exceeds the simulation's "due to model inaccuracies"."""
    seen = stereo_ellipse(frozen(cost, robot), costs[cost]).metrics
    simulated = ellipse(frozen(cost, robot), costs[cost]).metrics
    assert seen.tracking_error_mm_rms > simulated.tracking_error_mm_rms + 1.0
    assert seen.tracking_error_mm_max > simulated.tracking_error_mm_max
    assert 5.0 < seen.model_error_mm_max < 20.0  # the documented default model error
    assert 3.0 < seen.vision_error_mm_rms < 7.0  # and the default rig's measurement error


@pytest.mark.parametrize("cost", COSTS)
def test_online_adaptation_lowers_the_tracking_error_by_a_fifth(
    robot: ps.Robot, costs: dict[str, ps.Cost], cost: str
) -> None:
    """snac-online against the frozen critic, same seed, default rig and model error."""
    fixed = stereo_ellipse(frozen(cost, robot), costs[cost], seed=0).metrics
    adapted = stereo_ellipse(online(cost, robot), costs[cost], seed=0).metrics
    assert adapted.online_updates + adapted.online_rejected == 126 and adapted.online_updates > 60
    assert adapted.tracking_error_mm_rms <= 0.8 * fixed.tracking_error_mm_rms
    if cost == "joint-limit":
        for metrics in (fixed, adapted):
            assert metrics.limit_violations == 0
            assert metrics.joint_min_rad[3] > -1.25 and metrics.joint_max_rad[3] < 1.25


def test_same_seed_same_numbers(robot: ps.Robot, costs: dict[str, ps.Cost]) -> None:
    runs = [stereo_ellipse(online("joint-limit", robot), costs["joint-limit"], seed=3) for _ in range(2)]
    assert runs[0].metrics.to_json() | {"step_us_median": 0} == runs[1].metrics.to_json() | {
        "step_us_median": 0
    }
    a, b = (r.trajectories[0] for r in runs)
    assert isinstance(a, StereoTrajectory) and isinstance(b, StereoTrajectory)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_array_equal(a.pixels, b.pixels)
    other = stereo_ellipse(online("joint-limit", robot), costs["joint-limit"], seed=4)
    assert not np.array_equal(other.trajectories[0].q, a.q)


def test_the_trajectory_records_what_the_cameras_saw(robot: ps.Robot, costs: dict[str, ps.Cost]) -> None:
    result = stereo_ellipse(frozen("quadratic", robot), costs["quadratic"])
    t = result.trajectories[0]
    assert isinstance(t, StereoTrajectory)
    assert t.pixels.shape == (127, 2, 2) and t.desired_pixels.shape == (127, 2, 2)
    assert np.array_equal(t.pixels, np.round(t.pixels))  # centroids quantised to pixels
    np.testing.assert_allclose(
        result.metrics.camera_tracking_error_mm_rms, np.sqrt(np.mean(t.camera_error_norm[1:] ** 2)) * 1e3
    )
    assert result.experiment == "stereo-ellipse" and result.metrics.prediction == "model"


def test_baselines_run_through_the_same_loop(robot: ps.Robot, costs: dict[str, ps.Cost]) -> None:
    from powercube_snac.baselines import MinimumNorm

    result = stereo_ellipse(MinimumNorm(robot, gain=0.5), costs["quadratic"])
    assert result.controller == "minimum-norm" and result.metrics.online_updates == 0
    assert result.metrics.tracking_error_mm_rms < 20.0


def test_corrected_prediction_uses_the_measured_offset(robot: ps.Robot, costs: dict[str, ps.Cost]) -> None:
    literal = stereo_ellipse(frozen("joint-limit", robot), costs["joint-limit"]).metrics
    corrected = stereo_ellipse(
        frozen("joint-limit", robot), costs["joint-limit"], setup=StereoSetup(prediction="corrected")
    ).metrics
    assert corrected.prediction == "corrected"
    assert corrected.tracking_error_mm_rms < literal.tracking_error_mm_rms


def test_a_marker_that_leaves_the_image_stops_the_run(robot: ps.Robot, costs: dict[str, ps.Cost]) -> None:
    start_point = np.array([0.6, 0.0, 0.15])
    narrow = [
        PinholeCamera.look_at(p, start_point, horizontal_fov_deg=4.0)
        for p in ((1.5, -0.5, 1.0), (1.5, 0.5, 1.0))
    ]
    setup = StereoSetup(rig=StereoRig(*narrow))
    result = stereo_ellipse(frozen("quadratic", robot), costs["quadratic"], setup=setup)
    t = result.trajectories[0]
    assert t.failure is not None and "VisionError" in t.failure and len(t.dq) < 126
    assert any("stopped early" in note for note in result.metrics.notes)


def test_other_robots_are_not_applicable(panda: ps.Robot) -> None:
    from powercube_snac.baselines import MinimumNorm
    from powercube_snac.exceptions import ExperimentNotApplicable

    with pytest.raises(
        ExperimentNotApplicable, match="perturbed DH table of 'powercube'; 'panda' is another chain"
    ):
        stereo_ellipse(MinimumNorm(panda), ps.QuadraticCost(panda.nq))


@pytest.mark.parametrize(
    "settings", [{"cycles": 0}, {"cycles": 1.5}, {"max_iterations": 0}, {"epsilon_max": 0.0}]
)
def test_bad_tracking_settings_are_refused(
    robot: ps.Robot, costs: dict[str, ps.Cost], settings: dict[str, float]
) -> None:
    name = next(iter(settings))
    with pytest.raises(ps.InvalidInputError, match=f"positive.*{name}="):
        stereo_ellipse(frozen("quadratic", robot), costs["quadratic"], **settings)


def test_bad_setup_names_say_what_is_valid() -> None:
    with pytest.raises(
        ps.UnknownNameError, match="unknown prediction 'exact'; valid predictions: corrected, model"
    ):
        StereoSetup(prediction="exact")
    with pytest.raises(ps.UnknownNameError, match="valid learning targets: next, same"):
        StereoSetup(learning_target="later")


def test_comparison_runs_stereo_and_skips_snac_online_elsewhere(robot: ps.Robot, tmp_path: Path) -> None:
    from powercube_snac.comparison.plots import write_plots
    from powercube_snac.comparison.report import render
    from powercube_snac.experiments import paper_setup

    assert "stereo-ellipse" in EXPERIMENTS
    comparison = run_comparison(
        robot,
        [paper_setup().cost(robot, "quadratic")],
        critics=lambda cost: ps.pretrained(cost.name, robot),
        experiments=["ellipse", "stereo-ellipse"],
        controllers=["snac", "snac-online"],
        settings=Settings(),
    )
    rows = [(r.experiment, r.controller) for r in comparison.results]
    assert rows == [("ellipse", "snac"), ("stereo-ellipse", "snac"), ("stereo-ellipse", "snac-online")]
    assert comparison.skipped == [
        "ellipse / quadratic / snac-online: snac-online runs only in stereo-ellipse"
    ]
    document = json.loads(json.dumps(comparison.to_json()))
    assert document["skipped"] == comparison.skipped
    assert document["settings"]["stereo"]["noise_px"] == 0.5
    stereo_row = document["results"][1]["metrics"]
    assert stereo_row["camera_tracking_error_mm_rms"] > 0.0 and stereo_row["tracking_error_mm_rms"] > 0.0
    text = render(comparison)
    assert "== stereo-ellipse ==" in text and "camera rms [mm]" in text and "skipped:" in text
    written = {p.name for p in write_plots(comparison, tmp_path)}
    assert {"stereo-ellipse_vision_quadratic.png", "stereo-ellipse_error_quadratic.png"} <= written


def test_compare_cli_accepts_the_stereo_experiment(tmp_path: Path) -> None:
    from powercube_snac.compare import main

    out = tmp_path / "stereo.json"
    code = main(
        [
            "--experiments",
            "stereo-ellipse",
            "--costs",
            "joint-limit",
            "--controllers",
            "snac",
            "snac-online",
            "--no-progress",
            "--json",
            str(out),
        ]
    )
    assert code == 0
    rows = json.loads(out.read_text())["results"]
    assert [(r["experiment"], r["controller"]) for r in rows] == [
        ("stereo-ellipse", "snac"),
        ("stereo-ellipse", "snac-online"),
    ]


def cycle_rms(result: ExperimentResult, cycles: int) -> list[float]:
    error = result.trajectories[0].error_norm[1:] * 1e3
    return [float(np.sqrt(np.mean(chunk**2))) for chunk in np.split(error, cycles)]


@pytest.mark.parametrize("cost", COSTS)
def test_online_adaptation_keeps_improving_over_laps(
    robot: ps.Robot, costs: dict[str, ps.Cost], cost: str
) -> None:
    """Three laps: each lap 20 % better than the frozen critic's same lap, no late breakdown,
    every W_i stays monotone, theta_4 stays inside its bound."""
    controller = online(cost, robot)
    adapted = stereo_ellipse(controller, costs[cost], cycles=3)
    fixed = stereo_ellipse(frozen(cost, robot), costs[cost], cycles=3)
    laps, fixed_laps = cycle_rms(adapted, 3), cycle_rms(fixed, 3)
    assert laps[2] < laps[0]
    assert all(lap <= 0.8 * frozen_lap for lap, frozen_lap in zip(laps, fixed_laps))
    W = controller.critic.flat_weights
    assert np.linalg.eigvalsh(W + np.swapaxes(W, 1, 2)).min() > 0.0
    if cost == "joint-limit":
        assert adapted.metrics.limit_violations == 0
        assert adapted.metrics.joint_max_rad[3] < 1.25 and adapted.metrics.joint_min_rad[3] > -1.25


def test_comparison_skips_stereo_on_other_robots(panda: ps.Robot) -> None:
    comparison = run_comparison(
        panda,
        [ps.QuadraticCost(panda.nq)],
        critics=None,
        experiments=["stereo-ellipse"],
        controllers=["minimum-norm"],
        settings=Settings(),
    )
    assert comparison.results == []
    assert len(comparison.skipped) == 1
    assert comparison.skipped[0].startswith(
        "stereo-ellipse / quadratic / minimum-norm: stereo-ellipse simulates"
    )
