"""The peers (Pink, mink) set up as the QP baseline: its margin from the bounds."""

from __future__ import annotations

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.baselines import QP
from powercube_snac.controllers.peers import PEERS

PEER_MODULES = {"pink": ("pink",), "mink": ("mink", "mujoco")}


def _peer(name: str, robot: ps.Robot, **kwargs: object) -> ps.Controller:
    for module in PEER_MODULES[name]:
        pytest.importorskip(module)
    return PEERS[name](robot, **kwargs)


@pytest.fixture(scope="module")
def robot() -> ps.Robot:
    return ps.powercube()


@pytest.mark.parametrize("name", list(PEER_MODULES))
def test_a_peer_pressing_toward_a_bound_keeps_the_margin(robot, name) -> None:
    """A target beyond joint 4's upper bound: the peer's limits close a share of the way each
    step (Pink 0.5, mink 0.95), which without a margin reaches the bound in floating point, where
    the joint-limit cost is infinite; the peers keep the QP baseline's 1e-3 rad."""
    peer = _peer(name, robot)
    q = np.full(robot.nq, 0.3)
    q[3] = robot.upper[3] - 0.02
    beyond = q.copy()
    beyond[3] = robot.upper[3] + 0.3
    target = robot.positions(beyond[None])[0]
    for _ in range(60):
        q = q + peer.step(q, target)
    margin = QP(robot).margin
    assert robot.upper[3] - q[3] > 0.99 * margin, robot.upper[3] - q[3]


def test_a_negative_margin_or_one_leaving_no_room_is_refused(robot) -> None:
    with pytest.raises(ps.InvalidInputError, match="margin"):
        _peer("pink", robot, margin=-1e-3)
    with pytest.raises(ps.InvalidInputError, match="margin"):
        _peer("pink", robot, lower=np.zeros(robot.nq), upper=np.full(robot.nq, 1e-3))
