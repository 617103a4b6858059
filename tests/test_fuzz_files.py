"""Fuzzing ``FuzzyCritic.load`` and ``SNAC.load`` with truncated, bit-flipped and foreign ``.npz`` files.

The property: a file is refused with the package's error, or it loads as the
very critic that was saved (a flip in bytes that do not matter, such as a zip
timestamp). A different critic is never returned.
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import powercube_snac as ps
from fuzzing import call, fuzz
from powercube_snac.controllers.shipped import pretrained_path
from powercube_snac.critic import FuzzyCritic
from powercube_snac.critic_file import REQUIRED_FIELDS

GOOD = pretrained_path("quadratic").read_bytes()
ORIGINAL = FuzzyCritic.load(pretrained_path("quadratic"))


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz-files")


def _truncated(data: st.DataObject) -> bytes:
    return GOOD[: data.draw(st.integers(0, len(GOOD) - 1))]


def _flipped(data: st.DataObject) -> bytes:
    raw = bytearray(GOOD)
    for _ in range(data.draw(st.integers(1, 8))):
        raw[data.draw(st.integers(0, len(raw) - 1))] ^= 1 << data.draw(st.integers(0, 7))
    return bytes(raw)


def _foreign(data: st.DataObject) -> bytes:
    """An npz of arbitrary arrays, under the critic's field names or others."""
    names = st.sampled_from([*sorted(REQUIRED_FIELDS), "robot_name", "info", "checksum", "x"])
    arrays = st.dictionaries(
        names,
        hnp.arrays(
            st.sampled_from([np.float64, np.float32, np.int64, np.bool_, np.dtype("U8"), np.complex128]),
            hnp.array_shapes(min_dims=0, max_dims=5, min_side=0, max_side=5),
        ),
        max_size=12,
    )
    fields = data.draw(arrays)
    if data.draw(st.booleans()):  # start from the real fields, replace some
        with np.load(io.BytesIO(GOOD)) as npz:
            fields = {**dict(npz), **fields}
    stream = io.BytesIO()
    np.savez(stream, **fields)
    return stream.getvalue()


def _other_zip(data: st.DataObject) -> bytes:
    stream = io.BytesIO()
    with zipfile.ZipFile(stream, "w") as archive:
        archive.writestr(
            data.draw(st.sampled_from(["weights.npy", "a.txt", "format.npy"])), data.draw(st.binary())
        )
    return stream.getvalue()


def _noise(data: st.DataObject) -> bytes:
    return data.draw(st.binary(max_size=256))


MUTATIONS = [_truncated, _flipped, _foreign, _other_zip, _noise]


def _check(critic: FuzzyCritic | None, error: ps.PowercubeSnacError | None) -> None:
    if error is not None:
        assert isinstance(error, (ps.CriticFileError, ps.RobotMismatchError)), error
        return
    assert critic is not None
    assert critic.weights.tobytes() == ORIGINAL.weights.tobytes()
    assert (critic.cost, critic.robot_identity, critic.feedback_gain) == (
        ORIGINAL.cost,
        ORIGINAL.robot_identity,
        ORIGINAL.feedback_gain,
    )


@fuzz(1000)
@given(data=st.data())
def test_critic_load(folder: Path, data: st.DataObject) -> None:
    path = folder / "critic.npz"
    path.write_bytes(data.draw(st.sampled_from(MUTATIONS))(data))
    critic, error = call("FuzzyCritic.load", lambda: FuzzyCritic.load(path))
    _check(critic, error)


@fuzz(300)
@given(data=st.data())
def test_snac_load(folder: Path, robot: ps.Robot, data: st.DataObject) -> None:
    path = folder / "snac.npz"
    path.write_bytes(data.draw(st.sampled_from(MUTATIONS))(data))
    snac, error = call("SNAC.load", lambda: ps.SNAC.load(path, robot))
    _check(None if snac is None else snac.critic, error)
    if snac is not None:
        assert np.isfinite(snac.step(np.zeros(robot.nq), ps.paper.FIXED_TARGET)).all()
