"""Where the tracking experiments go: the paper's ellipse, a seeded family of paths, and their starts.

* :class:`EllipsePath`, eq. (18), and :func:`ellipse_start`, a configuration on
  its first point (the paper-like start :data:`POWERCUBE_START` for the PowerCube);
* :func:`path_family`: ellipses of random centre, semi-axes, height and tilt,
  straight segments out and back, and splines through random waypoints, each
  advancing a fixed arc length per instant (the paper's ellipse: 7.5 mm), and
  :func:`family_starts`, the ones the arm can follow with a start on each;
* :func:`ellipse_starts`: many seeded starts on the ellipse's first point, drawn
  before any controller runs (the paper-like start was picked on the quadratic
  SNAC's own run, its theta_4 range of Fig. 19, so a controller scored from it
  alone is scored on SNAC's ground).

Nothing here runs a controller: paths and starts are chosen without one.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import paper
from ..exceptions import InvalidInputError, WorkspaceError
from ..robots.robot import Robot
from ..validation import as_box, as_count

#: Start of the PowerCube on the ellipse (tip at x_d(t_0)), printed by
#: ``python -m powercube_snac start-search``: the quadratic SNAC's
#: theta_4 then spans (1.042, 1.541) rad, near the paper's (1.04, 1.53) (Fig. 19),
#: leaving (-1.25, 1.25) as in the paper, and no joint touches a hardware
#: limit; every joint starts inside the joint-limit bounds.
POWERCUBE_START = np.array([2.562996, -1.271759, -2.142655, 1.042215, -0.533277, 1.128925, 5.129447])


@dataclass(frozen=True)
class EllipsePath:
    """x_d(t_k) = centre + (a cos(rate k), b sin(rate k), 0), eq. (18).

    Attributes:
        centre: Centre [m].
        radii: Semi-axes (a, b) along x and y [m].
        rate: Angle per instant [rad].
        instants_per_cycle: Instants in one cycle.
        start_seed: Joint configuration [rad] the IK of the start x_d(t_0) begins
            from (:func:`ellipse_start`); the paper's ellipse carries
            :data:`POWERCUBE_START`, a fitted one none.
    """

    centre: tuple[float, float, float] = (paper.ELLIPSE_CENTRE_X, 0.0, paper.ELLIPSE_Z)
    radii: tuple[float, float] = (paper.ELLIPSE_RADIUS, paper.ELLIPSE_RADIUS)
    rate: float = paper.ELLIPSE_RATE
    instants_per_cycle: int = paper.INSTANTS_PER_CYCLE
    start_seed: tuple[float, ...] | None = tuple(POWERCUBE_START.tolist())

    def point(self, k: int | np.ndarray) -> np.ndarray:
        """Desired tip position(s) at instant(s) ``k`` [m]."""
        angle = self.rate * np.asarray(k, dtype=float)
        cx, cy, cz = self.centre
        a, b = self.radii
        return np.stack([cx + a * np.cos(angle), cy + b * np.sin(angle), np.full_like(angle, cz)], axis=-1)

    @classmethod
    def fitted(cls, lower: object, upper: object) -> EllipsePath:
        """The paper's ellipse scaled into another box.

        In the paper's cube the ellipse is centred, with semi-axes 0.3 of the
        box's x and y extents; this keeps those proportions for any box.
        """
        lo, hi = as_box(lower, upper)
        centre = (lo + hi) / 2.0
        extent = hi - lo
        return cls(
            centre=(float(centre[0]), float(centre[1]), float(centre[2])),
            radii=(0.3 * float(extent[0]), 0.3 * float(extent[1])),
            start_seed=None,
        )


#: The ellipse of eq. (18), from the paper-like start.
PAPER_ELLIPSE = EllipsePath()


def ellipse_start(
    robot: Robot,
    path: EllipsePath = PAPER_ELLIPSE,
    seed_configuration: object = None,
    *,
    clearance: float = 0.02,
    candidates: int = 4096,
    attempts: int = 32,
    seed: int = 0,
) -> np.ndarray:
    """A configuration whose tip is at the ellipse's first point x_d(t_0).

    With a ``seed_configuration``, Newton steps from it; else from the path's
    ``start_seed`` if it has one for this many joints (the paper's ellipse:
    :data:`POWERCUBE_START`). Otherwise from the middle of the joint range, kept if every
    joint ends ``clearance`` of its range inside its limits (a start on a limit
    stalls that joint and makes the joint-limit cost infinite). Failing that,
    from the ``attempts`` of ``candidates`` seeded uniform configurations whose
    tips lie nearest x_d(t_0), taking the solution that keeps the most
    clearance.

    Raises:
        WorkspaceError: No seed reaches x_d(t_0) inside the limits.
    """
    target = path.point(0)
    if seed_configuration is not None:
        return robot.solve_position(target, seed_configuration)
    if path.start_seed is not None and len(path.start_seed) == robot.nq:
        try:
            return robot.solve_position(target, np.array(path.start_seed))
        except WorkspaceError:
            pass  # a seed for another arm or place: search as for any path
    lower, upper = np.asarray(robot.lower), np.asarray(robot.upper)

    def margin(q: np.ndarray) -> float:
        return float(np.min(np.minimum(q - lower, upper - q) / (upper - lower)))

    try:
        q = robot.solve_position(target, (lower + upper) / 2.0)
        if margin(q) >= clearance:
            return q
    except WorkspaceError:
        pass
    seeds = np.random.default_rng(seed).uniform(lower, upper, size=(candidates, robot.nq))
    nearest = np.argsort(np.linalg.norm(robot.positions(seeds) - target, axis=1), kind="stable")
    best, best_margin = None, clearance
    for index in nearest[:attempts]:
        try:
            q = robot.solve_position(target, seeds[index])
        except WorkspaceError:
            continue
        if margin(q) >= best_margin:
            best, best_margin = q, margin(q)
    if best is None:
        raise WorkspaceError(
            f"no configuration of {robot.name} puts the tip at the ellipse's first point "
            f"{np.round(target, 4).tolist()} [m] with every joint {100 * clearance:.0f} % of its range "
            "inside its limits; fit the ellipse inside the reachable workspace "
            "(EllipsePath.fitted(*workspace_box(robot))) or pass a start configuration"
        )
    return best


#: Kinds of path in the family, in the order they are dealt out.
KINDS = ("ellipse", "segment", "spline")
#: Arc length per instant [m]: the paper's ellipse, 0.15 m x 0.05 rad.
STEP_LENGTH = paper.ELLIPSE_RADIUS * paper.ELLIPSE_RATE


@dataclass(frozen=True)
class TrackedPath:
    """One path of the family: its desired tip positions instant by instant.

    Attributes:
        kind: ``"ellipse"``, ``"segment"`` or ``"spline"``.
        points: x_d(t_0), ..., x_d(t_T) [m], ``(T + 1, 3)``.
    """

    kind: str
    points: np.ndarray

    @property
    def instants(self) -> int:
        """Instants to track (the start point excluded)."""
        return len(self.points) - 1


def _resample(dense: np.ndarray, step: float, instants: int) -> np.ndarray:
    """Points every ``step`` [m] of arc length along a dense polyline, at most ``instants + 1``."""
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(dense, axis=0), axis=1))])
    s = np.arange(0.0, arc[-1] + 1e-12, step)[: instants + 1]
    return np.stack([np.interp(s, arc, dense[:, j]) for j in range(3)], axis=1)


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix about a unit ``axis`` by ``angle`` [rad] (Rodrigues)."""
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * k @ k


def _ellipse(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """A dense closed ellipse: random semi-axes, yaw, tilt up to 30 deg, centre in the box."""
    a, b = rng.uniform(0.05, 0.15, size=2)
    yaw, tilt = rng.uniform(0.0, np.pi), rng.uniform(0.0, np.pi / 6.0)
    heading = rng.uniform(0.0, 2.0 * np.pi)
    tilt_axis = np.array([np.cos(heading), np.sin(heading), 0.0])
    rotation = _rotation(tilt_axis, tilt) @ _rotation(np.array([0.0, 0.0, 1.0]), yaw)
    angle = np.linspace(0.0, 2.0 * np.pi, 2001)
    local = np.stack([a * np.cos(angle), b * np.sin(angle), np.zeros_like(angle)], axis=1) @ rotation.T
    reach = np.abs(local).max(axis=0)
    centre = rng.uniform(lo + reach, np.maximum(hi - reach, lo + reach))
    return centre + local


def _segment(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """A straight segment at least 0.15 m long, out and back (a reversal mid-path)."""
    while True:
        a, b = rng.uniform(lo, hi, size=(2, 3))
        if np.linalg.norm(b - a) >= 0.15:
            t = np.linspace(0.0, 1.0, 1001)[:, None]
            return np.concatenate([a + t * (b - a), b + t[1:] * (a - b)])


def _spline(rng: np.random.Generator, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """A Catmull-Rom spline through 5 random waypoints in the box (clipped to it)."""
    waypoints = rng.uniform(lo, hi, size=(5, 3))
    padded = np.concatenate([waypoints[:1], waypoints, waypoints[-1:]])
    t = np.linspace(0.0, 1.0, 401)[:-1, None]
    pieces = []
    for p0, p1, p2, p3 in zip(padded, padded[1:], padded[2:], padded[3:]):
        pieces.append(
            0.5
            * (
                2.0 * p1
                + (p2 - p0) * t
                + (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3) * t**2
                + (3.0 * p1 - p0 - 3.0 * p2 + p3) * t**3
            )
        )
    return np.clip(np.concatenate([*pieces, waypoints[-1:]]), lo, hi)


_MAKERS = {"ellipse": _ellipse, "segment": _segment, "spline": _spline}


def path_family(
    count: int = 50,
    *,
    seed: int = 0,
    box: tuple[object, object] = (paper.CUBE_LOWER, paper.CUBE_UPPER),
    margin: float = 0.02,
    step: float = STEP_LENGTH,
    instants: int = paper.INSTANTS_PER_CYCLE,
    accept: Callable[[TrackedPath], bool] | None = None,
) -> list[TrackedPath]:
    """``count`` seeded paths inside ``box`` shrunk by ``margin`` [m], kinds dealt in turn.

    Args:
        count: Number of paths (ellipses, segments and splines in turn).
        seed: Seed of every draw; the same seed gives the same family.
        box: ``(lower, upper)`` corners [m].
        margin: Clearance from the box faces [m].
        step: Arc length per instant [m].
        instants: Cap of instants per path (one paper cycle by default).
        accept: Keeps a drawn path if it returns true (e.g. the arm can follow it);
            a refused path is drawn again.

    Raises:
        InvalidInputError: A non-positive count, step or cap, or a margin that empties the box.
        WorkspaceError: ``accept`` refused 20 paths for every one asked.
    """
    lo, hi = as_box(*box)
    lo, hi = lo + margin, hi - margin
    if int(count) != count or count < 1 or not step > 0.0 or int(instants) != instants or instants < 1:
        raise InvalidInputError(
            f"count and instants must be positive integers and step positive; got {count!r}, "
            f"{instants!r}, {step!r}"
        )
    if not np.all(lo < hi):
        raise InvalidInputError(f"a margin of {margin} m leaves no room in the box; use a smaller one")
    rng = np.random.default_rng(seed)
    out: list[TrackedPath] = []
    for _ in range(20 * int(count)):
        kind = KINDS[len(out) % len(KINDS)]
        path = TrackedPath(kind, _resample(_MAKERS[kind](rng, lo, hi), step, int(instants)))
        if accept is None or accept(path):
            out.append(path)
            if len(out) == count:
                return out
    raise WorkspaceError(
        f"only {len(out)} of {20 * int(count)} drawn paths were accepted; the box "
        f"{lo.tolist()} .. {hi.tolist()} [m] is largely out of reach: shrink or move it"
    )


def _solution_inside(
    robot: Robot,
    point: np.ndarray,
    pool: np.ndarray,
    tips: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    attempts: int,
) -> np.ndarray | None:
    """Newton steps to ``point`` from the ``attempts`` pool configurations nearest it; the first inside."""
    for index in np.argsort(np.linalg.norm(tips - point, axis=1), kind="stable")[:attempts]:
        try:
            q = robot.solve_position(point, pool[index])
        except WorkspaceError:
            continue
        if np.all((q > lower) & (q < upper)):
            return q
    return None


def path_start(
    robot: Robot,
    path: TrackedPath,
    pool: np.ndarray,
    lower: np.ndarray,
    upper: np.ndarray,
    *,
    clearance: float = 0.02,
) -> np.ndarray | None:
    """A start on the path's first point, if the whole path is in reach inside the bounds.

    The start is a Newton solution (``Robot.solve_position``) from one of the
    32 pool configurations nearest the first point, with every joint
    ``clearance`` of its range inside ``(lower, upper)``. The path is in reach
    if every 5th point has a solution strictly inside the bounds from one of
    the 8 pool configurations nearest it, each point on its own: no
    controller and no continuation decides which paths are kept.
    ``None`` if either fails.
    """
    tips = robot.positions(pool)
    span = upper - lower
    start = _solution_inside(
        robot, path.points[0], pool, tips, lower + clearance * span, upper - clearance * span, 32
    )
    if start is None:
        return None
    for point in path.points[5::5]:
        if _solution_inside(robot, point, pool, tips, lower, upper, 8) is None:
            return None
    return start


def family_starts(
    robot: Robot,
    bounds: tuple[np.ndarray, np.ndarray],
    *,
    paths: int = 50,
    seed: int = 0,
    box: tuple[object, object] = (paper.CUBE_LOWER, paper.CUBE_UPPER),
) -> list[tuple[TrackedPath, np.ndarray]]:
    """The family's paths in reach inside the joint ``bounds`` [rad], each with its start."""
    lower, upper = bounds
    pool = robot.sample_configurations(512, *box, seed=seed, joint_lower=lower, joint_upper=upper)
    starts: dict[int, np.ndarray] = {}

    def reachable(path: TrackedPath) -> bool:
        start = path_start(robot, path, pool, lower, upper)
        if start is not None:
            starts[id(path)] = start
        return start is not None

    return [(path, starts[id(path)]) for path in path_family(paths, seed=seed, box=box, accept=reachable)]


#: Starts of the ``ellipse-starts`` experiment.
STARTS = 20
#: Share of each joint's range a start keeps from the experiment's bounds.
CLEARANCE = 0.05


def ellipse_starts(
    robot: Robot,
    lower: object,
    upper: object,
    path: EllipsePath | None = None,
    *,
    count: int = STARTS,
    seed: int = 0,
    clearance: float = CLEARANCE,
    attempts: int = 100,
) -> np.ndarray:
    """``count`` configurations with the tip at x_d(t_0), each well inside ``[lower, upper]``.

    Args:
        robot: The robot.
        lower: Lower joint bounds of the experiment [rad].
        upper: Upper joint bounds [rad].
        path: The ellipse, eq. (18) by default.
        count: Starts wanted.
        seed: Seed of the random joint seeds; the same seed gives the same starts.
        clearance: Share of each joint's range a start keeps from ``lower`` and ``upper``.
        attempts: Random joint seeds tried per start wanted.

    Returns:
        ``(count, nq)`` starts, in the order they were found.

    Raises:
        InvalidInputError: ``count`` is not a positive integer or ``clearance`` is outside [0, 0.5).
        WorkspaceError: Fewer than ``count`` seeds reached x_d(t_0) with that clearance.
    """
    count = as_count(count, "count")
    if not 0.0 <= clearance < 0.5:
        raise InvalidInputError(f"clearance is a share of the joint range in [0, 0.5), got {clearance!r}")
    lo = np.broadcast_to(np.asarray(lower, dtype=float), (robot.nq,))
    hi = np.broadcast_to(np.asarray(upper, dtype=float), (robot.nq,))
    inner_lo, inner_hi = lo + clearance * (hi - lo), hi - clearance * (hi - lo)
    target = (path or EllipsePath()).point(0)
    rng = np.random.default_rng([seed, 2])
    found: list[np.ndarray] = []
    for _ in range(int(count) * attempts):
        try:
            q = robot.solve_position(target, rng.uniform(inner_lo, inner_hi))
        except WorkspaceError:
            continue
        if np.all((q > inner_lo) & (q < inner_hi)):
            found.append(q)
            if len(found) == count:
                return np.array(found)
    raise WorkspaceError(
        f"only {len(found)} of {int(count) * attempts} random seeds put the tip of {robot.name} at the "
        f"ellipse's first point {np.round(target, 4).tolist()} [m] with every joint {100 * clearance:.0f} % "
        f"of its range inside the bounds; ask for fewer than {count} starts, a smaller clearance, or "
        "fit the ellipse inside the reachable workspace"
    )
