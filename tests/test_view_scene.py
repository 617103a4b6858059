"""The viewer in a scene: the obstacles drawn where they are, every moving link coloured by its clearance."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import powercube_snac as ps
from browsing import browser_or_skip
from powercube_snac import view
from powercube_snac.experiments import find_experiment
from powercube_snac.experiments.clearance import clearances
from powercube_snac.scenes import Box, Capsule, Plane, Scene, Sphere
from powercube_snac.viewer import arm_geometry
from powercube_snac.viewer.browser import open_page
from powercube_snac.viewer.scene import NEAR, obstacle_json, shape_clearances


def _scene_data(page: Path) -> dict:
    text = page.read_text(encoding="utf-8")
    start = text.index('<script id="scene-data" type="application/json">') + 48
    return json.loads(text[start : text.index("</script>", start)])


def test_each_obstacle_is_drawn_at_its_own_pose() -> None:
    box = obstacle_json(Box(center=(0.4, 0.1, 0.3), size=(0.1, 0.2, 0.3), rpy=(0.3, -0.2, 1.0), name="b"))
    rotation = pin.rpy.rpyToMatrix(np.array([0.3, -0.2, 1.0]))
    expected = pin.SE3ToXYZQUAT(pin.SE3(rotation, np.array([0.4, 0.1, 0.3])))
    np.testing.assert_allclose(box["pose"], expected, atol=1e-5)
    assert box["type"] == "box" and box["size"] == [0.1, 0.2, 0.3] and box["name"] == "b"
    # A capsule's local z runs from its start to its end, its centre between them.
    capsule = obstacle_json(Capsule(start=(0.0, 0.0, 0.2), end=(0.3, 0.0, 0.6), radius=0.04))
    placement = pin.XYZQUATToSE3(np.array(capsule["pose"]))
    np.testing.assert_allclose(placement.translation, [0.15, 0.0, 0.4], atol=1e-5)
    np.testing.assert_allclose(placement.rotation[:, 2], [0.6, 0.0, 0.8], atol=1e-4)
    assert capsule["length"] == pytest.approx(0.5) and capsule["radius"] == 0.04
    # A plane is a square through its point, facing along its normal.
    plane = pin.XYZQUATToSE3(np.array(obstacle_json(Plane(point=(0, 0, 0.1), normal=(0, 1, 1)))["pose"]))
    np.testing.assert_allclose(plane.rotation[:, 2], np.array([0, 1, 1]) / np.sqrt(2), atol=1e-4)
    np.testing.assert_allclose(plane.translation, [0, 0, 0.1])
    assert obstacle_json(Sphere(center=(0.1, 0.2, 0.3), radius=0.05))["pose"][:3] == [0.1, 0.2, 0.3]


def test_a_links_clearance_is_the_nearest_pair_on_its_joint(robot: ps.Robot, rng) -> None:
    geometry = arm_geometry(robot, ps.powercube_urdf())
    scene = Scene([Sphere(center=(0.35, 0.0, 0.45), radius=0.08)], self_collision=True)
    world = scene.world(robot)
    Q = robot.sample_configurations(5, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=3)
    per_shape, lowest = shape_clearances(robot, geometry, world, Q)
    drawn = [obj for obj, shape in zip(geometry.geometry.geometryObjects, geometry.shapes) if shape]
    for k, q in enumerate(Q):
        found = world.distances(q)
        for s, obj in enumerate(drawn):
            joint = robot.model.getJointId(str(geometry.model.names[obj.parentJoint]))
            on = [d for d, pair in zip(found.distance, world.pair_joints[found.index]) if joint in pair]
            if obj.parentJoint == 0 or joint >= robot.model.njoints or not on:
                assert per_shape[k, s] == np.inf
            else:
                assert per_shape[k, s] == min(on)
        # Every joint of the arm carries a drawn shape: the nearest link is the arm's clearance.
        assert per_shape[k].min() == pytest.approx(world.clearance(q), abs=1e-12)
        assert lowest[k] == pytest.approx(world.clearance(q), abs=1e-12)


@pytest.fixture(scope="module")
def ellipse_obstacle_page(tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("view-scene") / "ellipse-obstacle.html"
    argv = ["--experiment", "ellipse-obstacle", "--cost", "clearance", "--controllers", "snac,minimum-norm"]
    assert view.main([*argv, "--html", str(out)]) == 0
    return out


def test_the_page_holds_the_experiments_scene_and_each_runs_clearance(
    robot: ps.Robot, ellipse_obstacle_page: Path
) -> None:
    data = _scene_data(ellipse_obstacle_page)
    settings = ps.experiments.Settings.of(ps.paper_setup())
    (scene,) = find_experiment("ellipse-obstacle").scenes(robot, settings)
    assert data["obstacles"] == [obstacle_json(o) for o in scene.obstacles]
    assert data["near_mm"] == NEAR * 1e3 and data["self_collision"] is False
    for arm in data["arms"]:
        along = clearances(robot, scene, np.array(arm["q"]))
        # The panel's figure is the run's clearance at each step (q as the page rounds it).
        np.testing.assert_allclose(arm["min_clearance_mm"], along * 1e3, atol=0.2)
        assert len(arm["clearance_mm"]) == len(arm["q"])
        assert len(arm["clearance_mm"][0]) == len(data["shapes"])
    # The ball sits where the unobstructed elbow goes: minimum norm runs into it.
    assert min(data["arms"][1]["min_clearance_mm"]) < 0.0


def test_a_scene_file_is_drawn_and_a_malformed_one_refused(tmp_path: Path, capsys) -> None:
    good = Scene([Box(center=(0.5, 0.3, 0.4), size=(0.1, 0.1, 0.1), name="crate")]).save(tmp_path / "s.json")
    out = tmp_path / "page.html"
    argv = ["--experiment", "fixed-target", "--controllers", "qp", "--steps", "5", "--html", str(out)]
    assert view.main([*argv, "--scene", str(good)]) == 0
    data = _scene_data(out)
    assert [o["name"] for o in data["obstacles"]] == ["crate"] and "clearance_mm" in data["arms"][0]
    bad = tmp_path / "bad.json"
    document = json.loads(good.read_text())
    document["obstacles"][0]["center"] = [0.5, 0.3]  # two coordinates
    bad.write_text(json.dumps(document))
    out.unlink()
    assert view.main([*argv, "--scene", str(bad)]) == 2
    assert "box center" in capsys.readouterr().err and not out.exists()


def test_without_a_scene_nothing_is_coloured_by_clearance(tmp_path: Path) -> None:
    out = tmp_path / "page.html"
    argv = ["--experiment", "fixed-target", "--controllers", "qp", "--steps", "5", "--html", str(out)]
    assert view.main(argv) == 0
    data = _scene_data(out)
    assert data["obstacles"] == [] and "clearance_mm" not in data["arms"][0]


@pytest.mark.slow  # a browser
def test_the_browser_draws_the_ball_and_reddens_the_link_in_it(ellipse_obstacle_page: Path) -> None:
    browser_or_skip()
    data = _scene_data(ellipse_obstacle_page)
    arm = data["arms"][1]  # minimum norm, which runs into the ball
    step = int(np.argmin(arm["min_clearance_mm"]))
    inside = int(np.nanargmin([np.inf if d is None else d for d in arm["clearance_mm"][step]]))
    far = [s for s, d in enumerate(arm["clearance_mm"][0]) if d is not None and d > NEAR * 1e3]
    with open_page(ellipse_obstacle_page) as opened:
        ball = opened.page.evaluate(
            "(() => { const o = window.powercubeView.viewer.scene_tree.find(['obstacles', 'ball']).object;"
            " o.updateMatrixWorld(true);"
            " return o.getWorldPosition(new MeshCat.THREE.Vector3()).toArray(); })()"
        )
        start_colour = opened.page.evaluate(f"window.powercubeView.shapeColour(1, {far[0]})")
        opened.show_step(step)
        hit_colour = opened.page.evaluate(f"window.powercubeView.shapeColour(1, {inside})")
        cell = opened.page.locator("#arms tr").nth(1).locator(".clearance")
        text, classes = cell.inner_text(), cell.get_attribute("class")
    x, y, z = data["obstacles"][0]["pose"][:3]
    np.testing.assert_allclose(ball, [x, z, -y], atol=1e-5)  # three.js's world is y-up: (x, z, -y)
    assert "#" + start_colour == arm["colour"]
    assert hit_colour == "d00000"
    assert text == f"d {arm['min_clearance_mm'][step]:.1f} mm" and "hit" in classes.split()
    assert opened.errors == []
