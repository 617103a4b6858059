"""FuzzyCritic: the 8 firing rules, eq. (12), eq. (10), updates and the .npz file."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

import powercube_snac as ps
from powercube_snac.critic import FuzzyCritic, membership_at_neighbour, riccati_weights


def random_critic(grid: int = 5, seed: int = 0, **kwargs: object) -> FuzzyCritic:
    weights = np.random.default_rng(seed).normal(size=(grid, grid, grid, 3, 3))
    kwargs = {"robot_identity": "test-arm", **kwargs}
    return FuzzyCritic(weights, **kwargs)  # type: ignore[arg-type]


def brute_force_costate(critic: FuzzyCritic, x: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Eq. (12) over the 2 nearest centres per axis, from every zone's Gaussian."""
    xc = np.clip(x, critic.lower, critic.upper)
    centres = critic.centres()
    mu = np.prod(np.exp(-((xc - centres) ** 2) / (2 * critic.width**2)), axis=1)
    cells = np.minimum(((xc - critic.lower) // critic.spacing).astype(int), critic.grid - 2)
    index = np.round((centres - critic.lower) / critic.spacing).astype(int)
    firing = np.all((index == cells) | (index == cells + 1), axis=1)
    W = critic.flat_weights
    return np.einsum("i,ijk,k->j", mu * firing, W, critic.feedback_gain * e) / np.sum(mu * firing)


def test_width_keeps_neighbours_under_five_percent() -> None:
    critic = random_critic()
    assert np.all(membership_at_neighbour(critic) < ps.paper.NEIGHBOUR_MEMBERSHIP)  # SPEC 3: < 5 %
    assert np.all(membership_at_neighbour(critic) > 0.04)  # and not much narrower
    np.testing.assert_allclose(critic.spacing, [0.125, 0.125, 0.075])
    assert critic.zone_count == 125


def test_eight_rules_fire_whatever_the_grid() -> None:
    for grid in (2, 5, 20):
        firing = random_critic(grid).firing(np.array([0.41, 0.02, 0.17]))
        assert firing.zones.shape == (8,) and len(set(firing.zones.tolist())) == 8
        assert firing.weights.sum() == pytest.approx(1.0)


@pytest.mark.parametrize("grid", [2, 5, 9])
def test_costate_is_eq_12_over_the_firing_rules(grid: int) -> None:
    critic = random_critic(grid, feedback_gain=0.5)
    rng = np.random.default_rng(1)
    for _ in range(200):
        x = rng.uniform(critic.lower - 0.05, critic.upper + 0.05)
        e = rng.normal(size=3) * 0.1
        expected = brute_force_costate(critic, x, e)
        np.testing.assert_allclose(critic.costate(x, e), expected, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(critic.costate_point(x, e), expected, rtol=1e-12, atol=1e-15)


def test_batch_matches_single_point() -> None:
    critic = random_critic()
    rng = np.random.default_rng(2)
    X = rng.uniform(critic.lower, critic.upper, size=(50, 3))
    E = rng.normal(size=(50, 3))
    batch = critic.costate(X, E)
    for x, e, lam in zip(X, E, batch):
        np.testing.assert_allclose(critic.costate_point(x, e), lam, rtol=1e-13, atol=1e-15)


def test_clamping_is_counted() -> None:
    critic = random_critic()
    critic.costate_point(np.array([0.45, 0.0, 0.15]), np.ones(3))
    assert critic.clamped_count == 0
    outside = np.array([0.9, 0.0, 0.15])
    lam = critic.costate_point(outside, np.ones(3))
    assert critic.clamped_count == 1
    np.testing.assert_allclose(lam, critic.costate_point(np.array([0.7, 0.0, 0.15]), np.ones(3)))
    critic.costate(np.array([[0.9, 0.0, 0.15], [0.4, 0.0, 0.1]]), np.ones((2, 3)))
    assert critic.clamped_count == 2


def test_uniform_critic_is_linear() -> None:
    W = np.arange(9.0).reshape(3, 3)
    critic = FuzzyCritic.uniform(W, feedback_gain=0.1)
    e = np.array([0.01, -0.02, 0.03])
    np.testing.assert_allclose(critic.costate_point(np.array([0.3, 0.1, 0.2]), e), W @ (0.1 * e))


def test_riccati_weights_solve_eq_10(robot: ps.Robot) -> None:
    _, J = robot.kinematics(np.array([0.1, 0.7, 0.0, 1.1, 0.2, 0.5, 0.0]))
    R = np.full(7, 2.0)
    W = riccati_weights(J, R)
    B = -J
    # P from W: W = (I + P B R^-1 B^T)^-1 P  <=>  P = W (I - B R^-1 B^T W)^-1 ... check the DARE directly.
    import scipy.linalg

    P = scipy.linalg.solve_discrete_are(np.eye(3), B, np.eye(3), np.diag(R))
    np.testing.assert_allclose((np.eye(3) + P @ B @ np.diag(1 / R) @ B.T) @ W, P, atol=1e-12)
    # The optimal costate satisfies the costate equation (9) on the linear model: W = Q + W A_cl ... via P.
    closed_loop = np.eye(3) - J @ np.diag(1 / R) @ J.T @ W
    np.testing.assert_allclose(W, P @ closed_loop, atol=1e-12)
    np.testing.assert_allclose(P, np.eye(3) + P @ closed_loop, atol=1e-12)


def test_update_descends_the_residual() -> None:
    critic = random_critic(feedback_gain=0.5)
    x, e = np.array([[0.42, 0.03, 0.11]]), np.array([[0.02, -0.01, 0.03]])
    target = np.array([[0.1, 0.2, -0.1]])
    before = np.linalg.norm(target - critic.costate(x, e))
    firing = critic.firing(x)
    critic.update(firing, e, target - critic.costate_from_firing(firing, e), np.array([100.0]))
    after = np.linalg.norm(target - critic.costate(x, e))
    assert after < before
    untouched = np.setdiff1d(np.arange(125), firing.zones[0])
    np.testing.assert_array_equal(
        critic.flat_weights[untouched], random_critic(feedback_gain=0.5).flat_weights[untouched]
    )


def test_save_load_bit_for_bit(tmp_path: Path) -> None:
    critic = random_critic(
        feedback_gain=0.1,
        cost={"name": "quadratic", "params": {"R_gain": 1.0}},
        robot_identity="abc",
        robot_name="arm",
        info={"seed": 3},
    )
    path = critic.save(tmp_path / "critic.npz")
    assert list(tmp_path.iterdir()) == [path]  # no temporary file left behind
    loaded = FuzzyCritic.load(path, robot_identity="abc")
    assert loaded.weights.tobytes() == critic.weights.tobytes()
    assert loaded.width.tobytes() == critic.width.tobytes()
    assert (loaded.feedback_gain, loaded.cost, loaded.robot_name, loaded.info) == (
        0.1,
        critic.cost,
        "arm",
        {"seed": 3},
    )


def test_load_refuses_another_robot(tmp_path: Path) -> None:
    path = random_critic(robot_identity="abc", robot_name="arm").save(tmp_path / "c.npz")
    with pytest.raises(ps.RobotMismatchError, match="trained for robot 'arm'"):
        FuzzyCritic.load(path, robot_identity="xyz")


def test_load_refuses_bad_files(tmp_path: Path) -> None:
    with pytest.raises(ps.CriticFileError, match="no such file"):
        FuzzyCritic.load(tmp_path / "missing.npz")
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a zip at all")
    with pytest.raises(ps.CriticFileError, match="not a readable"):
        FuzzyCritic.load(garbage)
    good = random_critic().save(tmp_path / "good.npz")
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good.read_bytes()[:-200])
    with pytest.raises(ps.CriticFileError):
        FuzzyCritic.load(truncated)
    foreign = tmp_path / "foreign.npz"
    np.savez(foreign, weights=np.zeros(3))
    with pytest.raises(ps.CriticFileError, match="missing fields"):
        FuzzyCritic.load(foreign)
    nan = tmp_path / "nan.npz"
    with np.load(good) as npz:
        fields = dict(npz)
    fields["weights"] = np.full((5, 5, 5, 3, 3), np.nan)
    np.savez(nan, **fields)
    with pytest.raises(ps.CriticFileError, match="checksum mismatch"):  # the checksum is read first
        FuzzyCritic.load(nan)
    del fields["checksum"]
    np.savez(nan, **fields)
    with pytest.raises(ps.CriticFileError, match="finite"):  # a file without one still has its fields checked
        FuzzyCritic.load(nan, require_checksum=False)
    assert zipfile.is_zipfile(good)


def _rewrite(path: Path, out: Path, **changes: object) -> Path:
    """``path``'s fields with ``changes`` (``None`` drops a field), saved as ``out``; checksum kept as is."""
    with np.load(path) as npz:
        fields = dict(npz)
    fields.update(changes)  # type: ignore[arg-type]
    np.savez(out, **{k: v for k, v in fields.items() if v is not None})
    return out


def test_checksum_refuses_an_edited_weight(tmp_path: Path) -> None:
    good = random_critic().save(tmp_path / "good.npz")
    weights = FuzzyCritic.load(good).weights.copy()
    weights[2, 2, 2, 0, 0] = np.nextafter(weights[2, 2, 2, 0, 0], np.inf)  # one bit
    edited = _rewrite(good, tmp_path / "edited.npz", weights=weights)
    with pytest.raises(ps.CriticFileError, match="checksum mismatch"):
        FuzzyCritic.load(edited)
    renamed = _rewrite(good, tmp_path / "renamed.npz", robot_name=np.array("another arm"))
    with pytest.raises(ps.CriticFileError, match="checksum mismatch"):
        FuzzyCritic.load(renamed)


def test_a_file_without_checksum_loads_only_when_asked(tmp_path: Path) -> None:
    good = random_critic().save(tmp_path / "good.npz")
    legacy = _rewrite(good, tmp_path / "legacy.npz", checksum=None)
    with pytest.raises(ps.CriticFileError, match=r"no checksum.*require_checksum=False"):
        FuzzyCritic.load(legacy)
    resaved = FuzzyCritic.load(legacy, require_checksum=False).save(tmp_path / "resaved.npz")
    assert FuzzyCritic.load(resaved).weights.tobytes() == FuzzyCritic.load(good).weights.tobytes()


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"weights": np.zeros((5, 5, 5, 3, 3), dtype=np.int64)}, "dtype int64, expected float64"),
        ({"weights": np.zeros((5, 5, 5, 3, 3), dtype=np.float32)}, "dtype float32"),
        ({"lower": np.zeros(4)}, "shape"),
        ({"feedback_gain": np.array([0.5, 0.5])}, "shape"),
        ({"cost": np.array(["quadratic"])}, "expected one string"),
        ({"cost": np.array("[1, 2]")}, "cost must be a JSON object"),
        ({"cost": np.array('{"name": 3}')}, "cost must be"),
        ({"info": np.array("not json")}, "invalid contents"),
        ({"format": np.array("powercube-snac-critic/0")}, "format"),
    ],
)
def test_load_validates_every_field(tmp_path: Path, changes: dict[str, object], message: str) -> None:
    good = random_critic().save(tmp_path / "good.npz")
    with pytest.raises(ps.CriticFileError):  # its stale checksum, if the field's type is not refused first
        FuzzyCritic.load(_rewrite(good, tmp_path / "bad.npz", **changes))
    with pytest.raises(ps.CriticFileError, match=message):  # no checksum: the field itself is checked
        FuzzyCritic.load(
            _rewrite(good, tmp_path / "bad.npz", checksum=None, **changes), require_checksum=False
        )


def test_the_shipped_critics_carry_a_valid_checksum() -> None:
    from powercube_snac.controllers.shipped import pretrained_path

    for name in ("quadratic", "joint-limit"):
        with np.load(pretrained_path(name)) as npz:
            assert "checksum" in npz.files
        FuzzyCritic.load(pretrained_path(name))  # require_checksum=True


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"weights": np.zeros((5, 5, 3, 3))}, "shape"),
        ({"weights": np.zeros((1, 5, 5, 3, 3))}, "2 <= g <= 64"),
        ({"weights": np.zeros((5, 5, 5, 3, 3)), "feedback_gain": 2.0}, "feedback gain"),
        (
            {"weights": np.zeros((5, 5, 5, 3, 3)), "lower": [0.0, 0.0, 0.0], "upper": [1.0, 1.0, 0.0]},
            "lower < upper",
        ),
        ({"weights": np.zeros((5, 5, 5, 3, 3)), "width": [0.1, -0.1, 0.1]}, "positive"),
    ],
)
def test_bad_construction(kwargs: dict[str, object], message: str) -> None:
    with pytest.raises(ps.InvalidInputError, match=message):
        FuzzyCritic(**kwargs)  # type: ignore[arg-type]


def test_a_critic_that_names_no_robot_is_not_saved(tmp_path: Path) -> None:
    with pytest.raises(ps.InvalidInputError, match="names the robot it was trained for"):
        random_critic(robot_identity="").save(tmp_path / "c.npz")
    assert list(tmp_path.iterdir()) == []
