from __future__ import annotations

import io
import json
import re
import subprocess
import sys
import urllib.error
import urllib.request
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import powercube_snac as ps
from browsing import browser_or_skip
from powercube_snac import view
from powercube_snac.controllers import make_controller
from powercube_snac.exceptions import UnknownNameError, URDFError, ViewerDependencyError
from powercube_snac.experiments import fixed_target
from powercube_snac.robots.examples import example_robot_data_path
from powercube_snac.viewer import arm_geometry, page, serve
from powercube_snac.viewer import geometry as page_geometry
from powercube_snac.viewer.browser import open_page


@pytest.fixture(scope="module")
def geometry(robot: ps.Robot) -> ps.viewer.ArmGeometry:
    return arm_geometry(robot, ps.powercube_urdf())


def test_shapes_sit_where_pinocchio_puts_the_link_frames(robot: ps.Robot, geometry, rng) -> None:
    q = rng.uniform(robot.lower, robot.upper, (3, robot.nq))
    poses = geometry.poses(q)
    assert poses.shape == (3, len(geometry.drawn), 7)
    data = robot.model.createData()
    for k in range(3):
        pin.forwardKinematics(robot.model, data, q[k])
        pin.updateFramePlacements(robot.model, data)
        for s, obj in enumerate(geometry.geometry.geometryObjects):
            expected = data.oMf[obj.parentFrame] * obj.placement
            np.testing.assert_allclose(poses[k, s], pin.SE3ToXYZQUAT(expected), atol=1e-9)
    # The tool tube of joint 7 ends at the tip: its centre plus half its length along its axis.
    tube = geometry.geometry.geometryObjects[len(geometry.drawn) - 1]
    rotation = pin.Quaternion(*poses[0, -1, [6, 3, 4, 5]]).toRotationMatrix()
    end = poses[0, -1, :3] + rotation[:, 2] * tube.geometry.halfLength
    np.testing.assert_allclose(end, robot.position(q[0]), atol=1e-9)


def test_an_arm_with_meshes_brings_them(panda: ps.Robot) -> None:
    collision = arm_geometry(panda, example_robot_data_path("panda_description/urdf/panda.urdf"), "collision")
    meshes = [shape for shape in collision.drawn if shape["type"] == "mesh"]
    assert len(meshes) >= 8
    assert {shape["format"] for shape in meshes} == {"stl"}
    assert not collision.skipped
    # The locked fingers are still drawn, on the hand.
    assert len(collision.drawn) == len(collision.geometry.geometryObjects) >= 10


def test_a_urdf_that_is_not_the_robots_is_refused(robot: ps.Robot) -> None:
    with pytest.raises(URDFError, match="are not in it; pass the robot's own URDF"):
        arm_geometry(robot, example_robot_data_path("panda_description/urdf/panda.urdf"))


def test_an_unknown_geometry_kind_is_refused(robot: ps.Robot) -> None:
    with pytest.raises(UnknownNameError, match="valid geometry kinds: collision, visual"):
        arm_geometry(robot, ps.powercube_urdf(), "inertial")


def test_missing_meshcat_says_how_to_install_it(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(page.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(ViewerDependencyError, match=r'pip install "powercube-snac\[view\]"') as info:
        page.library_script()
    assert isinstance(info.value, ImportError) and info.value.name == "meshcat"


def test_the_server_serves_the_page_on_localhost() -> None:
    server = serve("<html>the page</html>", port=0)
    try:
        host, port = server.server_address[:2]
        assert host == "127.0.0.1"
        with urllib.request.urlopen(f"http://{host}:{port}/") as response:
            assert response.read().decode() == "<html>the page</html>"
        with pytest.raises(urllib.error.HTTPError, match="404"):
            urllib.request.urlopen(f"http://{host}:{port}/elsewhere")
    finally:
        server.shutdown()


def test_the_command_serves_the_page_and_prints_its_url() -> None:
    argv = ["--experiment", "fixed-target", "--controllers", "minimum-norm", "--steps", "3", "--port", "0"]
    process = subprocess.Popen(
        [sys.executable, "-m", "powercube_snac.view", *argv], stdout=subprocess.PIPE, text=True
    )
    try:
        assert process.stdout is not None
        line = process.stdout.readline()
        url = re.fullmatch(r"serving the viewer on (http://127\.0\.0\.1:\d+/) \(Ctrl-C to stop\)\n", line)
        assert url is not None, line
        with urllib.request.urlopen(url.group(1), timeout=30) as response:
            text = response.read().decode()
        assert "window.powercubeView" in text and '"name":"minimum-norm"' in text
    finally:
        process.terminate()
        process.wait(timeout=30)


def test_a_port_in_use_exits_2_and_says_what_to_do(capsys) -> None:
    server = serve("taken", port=0)
    try:
        argv = ["--experiment", "fixed-target", "--controllers", "minimum-norm", "--steps", "2"]
        assert view.main([*argv, "--port", str(server.server_address[1])]) == 2
    finally:
        server.shutdown()
    assert "--port (0: any free port)" in capsys.readouterr().err


def test_another_arm_brings_its_meshes(tmp_path: Path) -> None:
    out = tmp_path / "panda.html"
    urdf = str(example_robot_data_path("panda_description/urdf/panda.urdf"))
    argv = ["--urdf", urdf, "--tip", "panda_hand_tcp", "--controllers", "minimum-norm"]
    argv += ["--geometry", "collision", "--experiment", "fixed-target", "--steps", "3"]
    assert view.main([*argv, "--html", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert text.count('"type":"mesh","format":"stl"') >= 8
    assert '"banded":[false,false,false,false,false,false,false]' in text


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--controllers", "snac,nope"], "unknown controller 'nope'"),
        (["--experiment", "fixed-target", "--run", "3", "--runs", "2"], "--run must be in"),
        (["--experiment", "ellipse", "--controllers", "snac-online"], "none of the controllers"),
        (["--tip", "tip"], "--tip needs --urdf"),
        (["--experiment", "ellipse", "--controllers", "minimum-norm", "--run", "1"], "pass --run below 1"),
    ],
)
def test_bad_options_exit_2_with_the_reason(argv: list[str], message: str, capsys, tmp_path: Path) -> None:
    assert view.main([*argv, "--html", str(tmp_path / "page.html")]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "page.html").exists()


def test_the_scene_holds_each_controllers_run(robot: ps.Robot, tmp_path: Path) -> None:
    out = tmp_path / "fixed.html"
    argv = ["--experiment", "fixed-target", "--cost", "joint-limit", "--controllers", "snac,qp", "--run", "1"]
    assert view.main([*argv, "--steps", "20", "--html", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    start = text.index('<script id="scene-data" type="application/json">') + 48
    scene = json.loads(text[start : text.index("</script>", start)])
    assert [arm["name"] for arm in scene["arms"]] == ["snac", "qp"]
    assert scene["steps"] == 21 and scene["title"] == "powercube: fixed-target, run 1, joint-limit cost"
    assert scene["joints"]["banded"] == [False, False, False, True, False, False, False]
    assert scene["joints"]["band_lower"][3] == -1.25 and scene["joints"]["band_upper"][3] == 1.25
    # The same run for both controllers: the same start, and the fixed target.
    assert scene["arms"][0]["q"][0] == scene["arms"][1]["q"][0]
    np.testing.assert_allclose(scene["target"], [ps.paper.FIXED_TARGET] * 21)
    # Run 1 is compare's run 1 (whatever --runs): the seeded starts do not depend on their count.
    cost = ps.paper_setup().cost(robot, "joint-limit")
    compare_run = fixed_target(make_controller("qp", robot, cost), cost, starts=5, steps=1).trajectories[1]
    np.testing.assert_allclose(scene["arms"][1]["q"][0], compare_run.q[0], atol=1e-5)
    assert "http://" not in text.replace("http://www.w3.org/", "") and "https://" not in text


# --- in a real browser -----------------------------------------------------------------------------


@pytest.fixture(scope="module", params=["quadratic", "joint-limit"])
def ellipse_page(request: pytest.FixtureRequest, tmp_path_factory: pytest.TempPathFactory) -> Path:
    browser_or_skip()
    out = tmp_path_factory.mktemp("view") / f"ellipse-{request.param}.html"
    argv = ["--experiment", "ellipse", "--cost", request.param, "--controllers", "snac,weighted-least-norm"]
    assert view.main([*argv, "--html", str(out)]) == 0
    return out


def _pixels(png: bytes) -> np.ndarray:
    from PIL import Image

    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float)


@pytest.mark.slow  # about 10 s each: an ellipse run per controller and a browser
def test_the_page_draws_the_arms_and_the_timeline_moves_them(ellipse_page: Path) -> None:
    with open_page(ellipse_page) as opened:
        before = _pixels(opened.canvas_png())
        # Not blank: WebGL drew the sky gradient, the grid and the arms ...
        assert len(np.unique(before.reshape(-1, 3), axis=0)) > 500
        # ... and the arms are a real part of it: hiding them (the legend's boxes) changes many pixels.
        for box in opened.page.locator("#arms input").all():
            box.uncheck()
        without_arms = _pixels(opened.canvas_png())
        for box in opened.page.locator("#arms input").all():
            box.check()
        assert (np.abs(before - without_arms).max(axis=2) > 30).mean() > 0.01
        shapes = opened.page.evaluate(
            "window.powercubeView.viewer.scene_tree.find(['arms']).object.children.length"
        )
        assert shapes == 2
        # Shape 11 is the tool tube of joint 7 (test_shapes_sit_where_pinocchio_puts_the_link_frames).
        tool = opened.page.evaluate("window.powercubeView.worldPosition(0, 11)")
        opened.show_step(63)
        moved = opened.page.evaluate("window.powercubeView.worldPosition(0, 11)")
        after = _pixels(opened.canvas_png())
        label = opened.page.inner_text("#step-label")
        errors = opened.page.inner_text("#arms")
    # Half an ellipse cycle later the tool has moved (the ellipse's diameter is 0.3 m) ...
    assert np.linalg.norm(np.subtract(moved, tool)) > 0.05
    # ... and so have the pixels.
    assert np.abs(after - before).max(axis=2).mean() > 1.0
    assert label == "step 63 / 126"
    assert errors.count(" mm") == 2
    assert opened.errors == []
    # Nothing but the page itself was loaded: no script, font or texture from anywhere.
    assert opened.requests == [ellipse_page.resolve().as_uri()]


@pytest.mark.slow
def test_play_runs_the_timeline(ellipse_page: Path) -> None:
    with open_page(ellipse_page) as opened:
        opened.page.click("#play")
        opened.page.wait_for_function("Number(document.getElementById('step').value) > 5", timeout=20_000)
        opened.page.click("#play")
        paused = opened.page.evaluate("Number(document.getElementById('step').value)")
        opened.page.wait_for_timeout(300)
        assert opened.page.evaluate("Number(document.getElementById('step').value)") == paused
        assert opened.page.inner_text("#play") == "play"


# -- where meshes may come from, who the server answers ---------------------------------------
TRIANGLE_STL = (
    "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 0.01 0 0\nvertex 0 0.01 0\n"
    "endloop\nendfacet\nendsolid t\n"
)


def _arm_with_mesh(folder: Path, filename: str) -> Path:
    """The PowerCube URDF in ``folder`` with link 7's module drawn by the mesh ``filename``."""
    folder.mkdir(parents=True, exist_ok=True)
    text = ps.powercube_urdf().replace('<box size="0.07 0.07 0.07"/>', f'<mesh filename="{filename}"/>', 1)
    path = folder / "arm.urdf"
    path.write_text(text)
    return path


def test_meshes_come_only_from_the_urdfs_tree_unless_allowed(robot: ps.Robot, tmp_path: Path) -> None:
    outside = tmp_path / "elsewhere" / "part.stl"
    outside.parent.mkdir()
    outside.write_text(TRIANGLE_STL)
    inside = tmp_path / "arm" / "meshes" / "part.stl"
    inside.parent.mkdir(parents=True)
    inside.write_text(TRIANGLE_STL)
    (inside.parent / "link.stl").symlink_to(outside)
    good = arm_geometry(robot, _arm_with_mesh(tmp_path / "arm", str(inside)))
    assert sum(shape["type"] == "mesh" for shape in good.drawn) == 1
    for name in (
        str(outside),
        str(inside.parent / "link.stl"),
        str(inside.parent / ".." / ".." / "elsewhere" / "part.stl"),
    ):
        urdf = _arm_with_mesh(tmp_path / "arm", name)
        with pytest.raises(URDFError, match="outside the URDF's folder and the packages it names"):
            arm_geometry(robot, urdf)
        allowed = arm_geometry(robot, urdf, meshes_anywhere=True)
        assert sum(shape["type"] == "mesh" for shape in allowed.drawn) == 1
    with pytest.raises(URDFError, match=r"nowhere \(the URDF was given as text\)"):
        arm_geometry(robot, _arm_with_mesh(tmp_path / "arm", str(inside)).read_text())


def test_package_meshes_of_a_shipped_arm_are_inside_its_package(panda: ps.Robot) -> None:
    urdf = example_robot_data_path("panda_description/urdf/panda.urdf")
    roots = page_geometry.mesh_roots(Path(urdf), Path(urdf).read_text())
    assert any(root.name == "example-robot-data" for root in roots)
    assert arm_geometry(panda, urdf).drawn  # every visual mesh lies in the package


@pytest.mark.parametrize(
    ("header", "host", "own"),
    [
        ("127.0.0.1:8765", "127.0.0.1", True),
        ("localhost:8765", "127.0.0.1", True),
        ("127.0.0.2:8765", "127.0.0.1", True),  # loopback is loopback
        ("evil.example:8765", "127.0.0.1", False),  # a DNS rebinding page's Host
        ("127.0.0.1:8766", "127.0.0.1", False),
        ("127.0.0.1", "127.0.0.1", False),
        ("", "127.0.0.1", False),
        (None, "127.0.0.1", False),
        ("[::1]:8765", "::1", True),
        ("10.1.2.3:8765", "0.0.0.0", True),
        ("box.lan:8765", "0.0.0.0", False),
        ("box.lan:8765", "box.lan", True),
        ("10.1.2.3:8765", "10.1.2.4", False),
    ],
)
def test_the_host_header_must_be_the_servers_address(header: str | None, host: str, own: bool) -> None:
    assert page.host_is_own(header, host, 8765) is own


def test_the_server_refuses_a_foreign_host_header() -> None:
    server = serve("<html>ok</html>", "127.0.0.1", 0)
    try:
        url = f"http://127.0.0.1:{server.server_address[1]}/"
        assert urllib.request.urlopen(url, timeout=10).read() == b"<html>ok</html>"
        request = urllib.request.Request(url, headers={"Host": "evil.example"})
        with pytest.raises(urllib.error.HTTPError) as refused:
            urllib.request.urlopen(request, timeout=10)
        assert refused.value.code == 421
    finally:
        server.shutdown()
