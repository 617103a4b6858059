"""The cases of an outside probe (issue 25), one test each: refused with the package's error, or working.

Each test names the case it pins down. The inputs are the probe's, not drawn:
every one of them escaped before (a builtin exception, a silent cast, a wrong
answer or an unbounded read).
"""

from __future__ import annotations

import io
import json
import signal
import struct
import subprocess
import sys
import textwrap
import time
import tracemalloc
import zipfile
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import powercube_snac as ps
from fuzzing import call, run_main
from powercube_snac.commands import COMMANDS
from powercube_snac.controllers import CONTROLLERS, SNAC, make_controller
from powercube_snac.controllers.shipped import pretrained_path
from powercube_snac.costs import make_cost
from powercube_snac.critic import FuzzyCritic
from powercube_snac.critic_file import MAX_JSON_DEPTH, file_checksum
from powercube_snac.robots.powercube import powercube_urdf

TARGET = np.array([0.3, 0.1, 0.5])


def refused(entry: str, function: Callable[[], Any], error: type[Exception] = ps.PowercubeSnacError) -> str:
    """The message of the package error ``function`` raises (any other exception fails the test)."""
    result, exc = call(entry, function)
    assert exc is not None, f"{entry} accepted it and returned {result!r}"
    assert isinstance(exc, error), exc
    return str(exc)


# -- what the README promises --------------------------------------------------------------
TEXT = [["0.1"] * 7, np.array(["0.1"] * 7), [b"0.1"] * 7, "0.1 0.2"]


@pytest.mark.parametrize("q", TEXT, ids=["str-list", "str-array", "bytes-list", "str"])
def test_strings_are_refused_for_q(robot: ps.Robot, q: object) -> None:
    snac = ps.pretrained("quadratic", robot)
    assert "q" in refused("snac.step", lambda: snac.step(q, TARGET), ps.InvalidInputError)
    refused("Robot.kinematics", lambda: robot.kinematics(q), ps.InvalidInputError)


@pytest.mark.parametrize(
    "x_d", [["0.3", "0.1", "0.5"], np.array([b"0.3", b"0.1", b"0.5"])], ids=["str", "bytes"]
)
def test_strings_are_refused_for_a_position_target(robot: ps.Robot, x_d: object) -> None:
    snac = ps.pretrained("quadratic", robot)
    refused("snac.step", lambda: snac.step(np.zeros(robot.nq), x_d), ps.InvalidInputError)


def test_strings_are_refused_for_a_pose_target() -> None:
    target = [[str(v) for v in row] for row in np.eye(4)]
    message = refused("PoseTask.check_target", lambda: ps.make_task("pose").check_target(target))
    assert "not text" in message


def test_a_joint_axis_of_zero_is_refused() -> None:
    xml = powercube_urdf().replace('<axis xyz="0.0 0.0 1.0"/>', '<axis xyz="0 0 0"/>', 1)
    assert xml != powercube_urdf()
    message = refused(
        "Robot.from_urdf_string", lambda: ps.Robot.from_urdf_string(xml, tip="tip"), ps.URDFError
    )
    assert "axis" in message


# -- builtin errors instead of ours ------------------------------------------------------
def _pose_critics(robot: ps.Robot) -> Callable[[ps.Cost], SNAC]:
    def critics(cost: ps.Cost) -> SNAC:
        critic = FuzzyCritic.uniform(np.eye(6), grid=3, task="pose", lower=[-1, -1, 0], upper=[1, 1, 1])
        return SNAC(robot, critic, cost, task="pose")

    return critics


POSE_CONTROLLERS = [name for name in CONTROLLERS if name != "snac-online"]  # it learns positions only


@pytest.mark.parametrize("name", POSE_CONTROLLERS)
def test_a_ragged_pose_target_is_refused_by_every_pose_controller(robot: ps.Robot, name: str) -> None:
    if name in ("pink", "mink"):
        pytest.importorskip(name)
    controller = make_controller(
        name, robot, make_cost(robot, "quadratic"), task="pose", critics=_pose_critics(robot)
    )
    ragged = [[1.0, 0.0, 0.0, 0.3], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0, 0.5], [0.0, 0.0, 0.0, 1.0]]
    refused(f"{name}.step", lambda: controller.step(np.zeros(robot.nq), ragged), ps.InvalidInputError)


CALLS: dict[str, Callable[[ps.Robot], object]] = {
    "SNAC.load(None, robot)": lambda robot: SNAC.load(None, robot),  # type: ignore[arg-type]
    "SNAC.load(path, None)": lambda robot: SNAC.load(pretrained_path("quadratic"), None),  # type: ignore[arg-type]
    "pretrained([name])": lambda robot: ps.pretrained(["quadratic"]),  # type: ignore[arg-type]
    "pretrained({})": lambda robot: ps.pretrained({}),  # type: ignore[arg-type]
    "train(None)": lambda robot: ps.train(None),  # type: ignore[arg-type]
    "train(targets=True)": lambda robot: ps.train(robot, targets=True, progress=False),
    "train(grid=10**5)": lambda robot: ps.train(robot, grid=10**5, progress=False),
    "train(callback=3)": lambda robot: ps.train(robot, targets=10, callback=3, progress=False),  # type: ignore[arg-type]
    "Robot.from_urdf(None)": lambda robot: ps.Robot.from_urdf(None, tip="tip"),  # type: ignore[arg-type]
    "locked={'j': 'abc'}": lambda robot: _panda(locked={"panda_finger_joint1": "abc"}),
    "locked={'j': nan}": lambda robot: _panda(locked={"panda_finger_joint1": float("nan")}),
    "sample_configurations(n='a')": lambda robot: robot.sample_configurations("a", [-1, -1, 0], [1, 1, 1]),
    "sample_configurations(n=None)": lambda robot: robot.sample_configurations(None, [-1, -1, 0], [1, 1, 1]),
    "sample_configurations(inverted bounds)": lambda robot: robot.sample_configurations(
        2, [-1, -1, 0], [1, 1, 1], joint_lower=robot.upper, joint_upper=robot.lower
    ),
    "SNAC(robot, uniform critic)": lambda robot: SNAC(robot, FuzzyCritic.uniform(np.eye(3))),
}


def _panda(**kwargs: Any) -> ps.Robot:
    from powercube_snac.robots.examples import EXAMPLE_ROBOTS, example_robot_data_path

    path, tip = EXAMPLE_ROBOTS["panda"][:2]
    return ps.Robot.from_urdf(example_robot_data_path(path), tip=tip, **kwargs)


@pytest.mark.parametrize("case", list(CALLS))
def test_a_bad_call_raises_the_package_error(robot: ps.Robot, case: str) -> None:
    message = refused(case, lambda: CALLS[case](robot))
    assert message  # every refusal says what to do


# -- accepted, then wrong ------------------------------------------------------------------
def test_a_critic_box_beyond_a_kilometre_is_refused() -> None:
    refused(
        "FuzzyCritic",
        lambda: FuzzyCritic.uniform(np.eye(3), grid=3, lower=[-1e308] * 3, upper=[1e308] * 3),
        ps.InvalidInputError,
    )


@pytest.mark.parametrize("value", [1e308, -1e308, 1e200])
@pytest.mark.parametrize("name", ["mink", "pink", "snac", "qp"])
def test_a_huge_configuration_is_refused(robot: ps.Robot, name: str, value: float) -> None:
    if name in ("pink", "mink"):
        pytest.importorskip(name)
    controller = make_controller(
        name, robot, make_cost(robot, "quadratic"), critics=lambda c: ps.pretrained(c.name)
    )
    refused(f"{name}.step", lambda: controller.step(np.full(robot.nq, value), TARGET), ps.InvalidInputError)


@pytest.mark.parametrize("method", ["positions", "kinematics_batch"])
def test_complex_configurations_are_refused_not_cast(robot: ps.Robot, method: str) -> None:
    Q = np.zeros((3, robot.nq), dtype=complex) + 0.1j
    message = refused(f"Robot.{method}", lambda: getattr(robot, method)(Q), ps.InvalidInputError)
    assert "complex" in message


def _edited(tmp_path: Path, **changes: np.ndarray) -> Path:
    """The shipped quadratic critic with ``changes`` to its fields and the checksum recomputed."""
    with np.load(pretrained_path("quadratic")) as npz:
        fields = {**dict(npz), **changes}
    fields["checksum"] = np.array(file_checksum(fields))
    path = tmp_path / "edited.npz"
    np.savez(path, **fields)  # type: ignore[arg-type]
    return path


def test_weights_scaled_by_1e300_are_refused_on_load(tmp_path: Path) -> None:
    with np.load(pretrained_path("quadratic")) as npz:
        weights = npz["weights"] * 1e300
    path = _edited(tmp_path, weights=weights)
    message = refused("FuzzyCritic.load", lambda: FuzzyCritic.load(path), ps.CriticFileError)
    assert "K W reach" in message


@pytest.mark.parametrize(
    "cost",
    [
        {"name": "joint-limit", "params": {}},
        {"name": "joint-limit", "params": {"lower": "x", "upper": 3}},
        {"name": "quadratic", "params": {"R_gain": [1, 2]}},
        {"name": "quadratic", "params": []},
    ],
    ids=["missing", "wrong-type", "wrong-shape", "not-a-mapping"],
)
def test_cost_parameters_of_a_critic_file_are_checked(tmp_path: Path, robot: ps.Robot, cost: dict) -> None:
    path = _edited(tmp_path, cost=np.array(json.dumps(cost)))
    refused("SNAC.load", lambda: SNAC.load(path, robot), ps.CriticFileError)


# -- files ------------------------------------------------------------------------------------
@pytest.mark.parametrize("field", ["info", "cost", "task"])
def test_a_deeply_nested_json_field_is_refused(tmp_path: Path, field: str) -> None:
    for depth in (MAX_JSON_DEPTH + 1, 5_000, 100_000):  # past the bound, Python's recursion, the size
        nested = '{"a": ' * depth + "1" + "}" * depth
        path = _edited(tmp_path, **{field: np.array(nested)})
        refused("FuzzyCritic.load", lambda path=path: FuzzyCritic.load(path), ps.CriticFileError)


def test_the_checksum_is_checked_before_any_json_is_parsed(tmp_path: Path) -> None:
    path = _edited(tmp_path)
    with np.load(path) as npz:
        fields = {**dict(npz), "info": np.array("[" * 50_000)}  # the checksum is now wrong
    np.savez(path, **fields)  # type: ignore[arg-type]
    assert "checksum mismatch" in refused("FuzzyCritic.load", lambda: FuzzyCritic.load(path))


def _zeros_bomb(path: Path, mebibytes: int, declared: int | None = None) -> Path:
    """A critic-shaped ``.npz`` whose ``weights.npy`` is ``mebibytes`` MiB of zeros, deflated (~1000:1).

    Written by hand (one member, no zip64), as a bomb is: zipfile would take a
    minute to deflate a GiB; a deflate stream of zeros repeats after the first
    MiB once flushed. ``declared``: the uncompressed size the archive claims.
    """
    header = io.BytesIO()
    shape = (mebibytes * 2**20 // 8,)
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False, "shape": shape})
    deflate, zeros = zlib.compressobj(9, zlib.DEFLATED, -15), bytes(2**20)
    first = deflate.compress(header.getvalue() + zeros) + deflate.flush(zlib.Z_SYNC_FLUSH)
    repeated = deflate.compress(zeros) + deflate.flush(zlib.Z_SYNC_FLUSH)
    data = first + repeated * (mebibytes - 2) + deflate.compress(zeros) + deflate.flush()
    crc = zlib.crc32(header.getvalue())
    for _ in range(mebibytes):
        crc = zlib.crc32(zeros, crc)
    size = len(header.getvalue()) + mebibytes * 2**20 if declared is None else declared
    name = b"weights.npy"
    local = struct.pack("<IHHHHHIIIHH", 0x04034B50, 20, 0, 8, 0, 0x21, crc, len(data), size, len(name), 0)
    central = struct.pack(
        "<IHHHHHHIIIHHHHHII",
        0x02014B50,
        20,
        20,
        0,
        8,
        0,
        0x21,
        crc,
        len(data),
        size,
        len(name),
        0,
        0,
        0,
        0,
        0,
        0,
    )
    offset = len(local) + len(name) + len(data)
    end = struct.pack("<IHHHHIIH", 0x06054B50, 0, 0, 1, 1, len(central) + len(name), offset, 0)
    path.write_bytes(local + name + data + central + name + end)
    return path


def test_the_bomb_is_what_it_claims(tmp_path: Path) -> None:
    """The test's bomb is a valid archive of zeros (a bomb zipfile cannot read would prove nothing)."""
    path = _zeros_bomb(tmp_path / "bomb.npz", 8)
    with zipfile.ZipFile(path) as archive, archive.open("weights.npy") as stream:
        assert archive.testzip() is None
        weights = np.lib.format.read_array(stream)
    assert weights.shape == (2**20,) and not weights.any()


def _refused_in_memory(path: Path) -> tuple[str, float]:
    """The message of refusing the critic file ``path``, and the peak memory allocated meanwhile [bytes]."""
    tracemalloc.start()
    try:
        message = refused("FuzzyCritic.load", lambda: FuzzyCritic.load(path), ps.CriticFileError)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return message, peak


def test_a_compressed_zeros_file_is_refused_in_little_memory(tmp_path: Path) -> None:
    path = _zeros_bomb(tmp_path / "bomb.npz", 1024)
    assert 0.9e6 < path.stat().st_size < 1.2e6  # the 1 MB file, 1 GiB inside
    message, peak = _refused_in_memory(path)
    assert "declares" in message
    assert peak < 100e6, f"{peak / 1e6:.1f} MB"


def test_a_member_that_lies_about_its_size_is_refused(tmp_path: Path) -> None:
    path = _zeros_bomb(tmp_path / "bomb.npz", 64, declared=4096)  # zipfile stops reading at 4 KiB
    message, peak = _refused_in_memory(path)
    assert "Bad CRC" in message or "holds no array" in message
    assert peak < 10e6, f"{peak / 1e6:.1f} MB"


def test_an_emptied_robot_identity_is_refused_by_every_loader(tmp_path: Path, robot: ps.Robot) -> None:
    path = _edited(tmp_path, robot_identity=np.array(""))
    assert "names no robot" in refused("FuzzyCritic.load", lambda: FuzzyCritic.load(path))
    refused("SNAC.load", lambda: SNAC.load(path, robot))


def test_a_signed_critic_loads_with_its_key_and_an_edited_one_does_not(
    tmp_path: Path, robot: ps.Robot
) -> None:
    key = b"shared secret of the lab, 32 b!!"
    signed = ps.pretrained("quadratic", robot).save(tmp_path / "signed.npz", key=key)
    assert (
        SNAC.load(signed, robot, key=key).critic.weights.tobytes()
        == FuzzyCritic.load(pretrained_path("quadratic")).weights.tobytes()
    )
    FuzzyCritic.load(signed)  # without a key the signature is not asked for
    with np.load(signed) as npz:
        fields = {**dict(npz), "weights": npz["weights"] * 2}
    fields["checksum"] = np.array(file_checksum(fields))  # what anyone can recompute
    np.savez(tmp_path / "edited.npz", **fields)  # type: ignore[arg-type]
    assert "signature mismatch" in refused(
        "FuzzyCritic.load", lambda: FuzzyCritic.load(tmp_path / "edited.npz", key=key)
    )
    assert "signature mismatch" in refused(
        "FuzzyCritic.load", lambda: FuzzyCritic.load(signed, key=b"another key, 16+")
    )
    assert "not signed" in refused(
        "FuzzyCritic.load", lambda: FuzzyCritic.load(pretrained_path("quadratic"), key=key)
    )
    refused("FuzzyCritic.save", lambda: FuzzyCritic.load(signed).save(tmp_path / "short.npz", key=b"short"))


# -- commands -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "argv",
    [
        ["train", "--targets", "100000", "--out", "{file}/critic.npz"],
        ["train", "--targets", "100000", "--report", "/proc/report.json"],
        ["compare", "--json", "{file}/results.json"],
        ["compare", "--plots", "/proc/plots"],
        ["view", "--html", "/proc/page.html"],
        ["view", "--port", "70000"],
        ["view", "--port", "-1"],
        ["fronts", "--json", "/proc/fronts.json"],
        ["fronts", "--plot", "{file}"],
        ["tune", "--out", "{file}/tuned.json"],
        ["screenshot", "page.html", "/proc/shot.png"],
    ],
    ids=lambda argv: "-".join(argv[:2]).replace("--", ""),
)
def test_an_unwritable_output_or_bad_port_is_refused_before_any_work(tmp_path: Path, argv: list[str]) -> None:
    a_file = tmp_path / "a-file"
    a_file.write_text("")
    argv = [word.replace("{file}", str(a_file)) for word in argv]
    (status, out, err), _ = call(
        f"python -m powercube_snac {argv[0]}", lambda: run_main(COMMANDS[argv[0]], argv[1:])
    )
    assert status == 2, (out, err)
    assert err.startswith("error: ") and err.count("\n") == 1 and "Traceback" not in err, err
    # The parser's own one-line error (CommandParser.error): refused while parsing, before any work.
    assert err.rstrip().endswith("--help)"), err
    assert list(tmp_path.iterdir()) == [a_file]  # and nothing was left behind


def test_sigterm_removes_the_temporary_file_of_a_write(tmp_path: Path) -> None:
    target = tmp_path / "out.json"
    script = textwrap.dedent(
        f"""
        import time
        from powercube_snac.cli import run_command
        from powercube_snac.files import write_atomically

        def write(stream):
            stream.write(b"half")
            stream.flush()
            time.sleep(60)

        run_command(lambda: write_atomically({str(target)!r}, write) and 0)
        """
    )
    process = subprocess.Popen([sys.executable, "-c", script])
    deadline = time.monotonic() + 60
    while not list(tmp_path.glob(".out.json.*.tmp")):
        assert process.poll() is None and time.monotonic() < deadline, "the writer never started"
        time.sleep(0.05)
    process.send_signal(signal.SIGTERM)
    assert process.wait(timeout=30) == 128 + signal.SIGTERM
    assert list(tmp_path.iterdir()) == []  # neither the file nor its temporary one
