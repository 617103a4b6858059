"""Clearance: R(theta) grows as any pair of shapes comes closer than an influence distance.

The joint-limit cost's rule (eq. 16) on another criterion H: R_i = 1 +
|dH/dtheta_i| where |dH/dtheta_i| grows. H is a barrier in the signed
distances d_p of the scene's pairs (:mod:`powercube_snac.scenes`), plus, by
default, Zghal's joint-limit criterion (eq. 14) on the cost's bounds.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .. import paper
from ..exceptions import CollisionModelError, InvalidInputError, UnknownNameError, URDFError
from ..robots.examples import example_robot_data_path
from ..robots.robot import Robot
from ..robots.source import RobotSource
from ..scenes import Scene
from ..scenes.damper import SAFETY_DISTANCE
from ..validation import is_real_number
from .cost import Cost, InputWeights, SmoothWeights
from .joint_limit import RULES, JointLimitCost
from .quadratic import QuadraticCost

if TYPE_CHECKING:
    from ..scenes import CollisionWorld

#: Distances at or below this fraction of the influence distance are evaluated there (finite R).
_FLOOR = 1e-3


class ClearanceCost(Cost):
    """R_i = 1 + |dH/dtheta_i| while |dH/dtheta_i| grows (eq. 16's rule), H the clearance barrier.

    With d_p the signed distance of pair p of the scene [m] and d_i the
    influence distance,

        H_c(theta) = sum over pairs with d_p < d_i of (d_i / d_p - 1)^2,

    infinite once a pair touches (d_p <= 0), and

        dH_c/dtheta = sum_p -2 (d_i / d_p - 1) (d_i / d_p^2) dd_p/dtheta,

    dd_p/dtheta from the witness points and joint Jacobians
    (:class:`~powercube_snac.scenes.CollisionWorld`). Why this barrier: like
    Zghal's H it is dimensionless and infinite at contact, so a run that
    touches has an infinite cost as one that reaches a joint limit; its value
    and slope are zero at d_i, so R is continuous as a pair enters the zone
    (a log barrier's slope is not, and R would jump); and it is a sum over the
    close pairs, so two links near an obstacle weigh more than one.

    With ``joint_limits`` (the default) H = H_c + H_JL, Zghal's H on
    ``lower``/``upper``: one criterion and one gradient, so the rule of eq. (16),
    the nullspace gradient (-grad H) and the weighted least norm (W = R) work
    on it unchanged. (Two costs could not be summed in R without choosing how
    their rules and states combine.) ``joint_limits=False`` leaves H_JL out;
    the bounds are still the ones runs and starts respect.

    The rules are the joint-limit cost's (:data:`~powercube_snac.costs.joint_limit.RULES`):
    ``"previous"`` (the state is the previous |dH/dtheta|, ``NaN`` before the
    first step), ``"direction"`` (stateless, the step's direction) and
    ``"always"``. At or past contact the gradient is taken at
    d_p = 1e-3 d_i, so R stays finite and points out of the collision.

    Attributes:
        robot: The robot whose shapes are checked (its ``source`` travels in :meth:`params`).
        scene: The obstacles and the self-collision setting.
        world: The robot in the scene (pairs, distances, gradients).
        influence_distance: d_i [m].
        joint_limits: Whether H includes Zghal's criterion.
        lower: Lower joint bounds [rad].
        upper: Upper joint bounds [rad].
        rule: What "|dH/dtheta_i| grows" compares.
    """

    name = "clearance"
    scene: Scene
    bounded = True
    switching = True
    needs_scene = True

    def __init__(
        self,
        robot: Robot,
        scene: Scene,
        *,
        influence_distance: float = 0.05,
        joint_limits: bool = True,
        lower: np.ndarray | None = None,
        upper: np.ndarray | None = None,
        feedback_gain: float = paper.K_JOINT_LIMIT,
        rule: str = "previous",
    ) -> None:
        """Create the cost.

        Args:
            robot: The robot (loaded from a URDF: its shapes are read from it).
            scene: The obstacles and whether self-collision counts.
            influence_distance: d_i [m] > 0: pairs farther apart do not count.
            joint_limits: Add Zghal's joint-limit criterion on the bounds to H.
            lower: Lower joint bounds [rad], the robot's by default.
            upper: Upper joint bounds [rad].
            feedback_gain: K (0.1, as the paper's joint-limit cost).
            rule: One of :data:`~powercube_snac.costs.joint_limit.RULES`.

        Raises:
            InvalidInputError: A scene that is not a :class:`Scene`, a
                non-positive influence distance, bad bounds.
            UnknownNameError: An unknown rule.
            CollisionModelError: The robot's shapes cannot be built.
        """
        if not isinstance(scene, Scene):
            raise InvalidInputError(
                f"the clearance cost needs scene=Scene(...) (powercube_snac.scenes), got {scene!r}"
            )
        if not (is_real_number(influence_distance) and 0.0 < _length(influence_distance) < np.inf):
            raise InvalidInputError(
                f"influence_distance must be a positive length [m], got {influence_distance!r}"
            )
        if rule not in RULES:
            raise UnknownNameError("clearance rule", str(rule), RULES)
        lower = robot.lower if lower is None else lower
        upper = robot.upper if upper is None else upper
        # Validates the bounds (and gives Zghal's H when joint_limits is set).
        self._limits = JointLimitCost(lower, upper, feedback_gain=feedback_gain, rule=rule)
        if self._limits.nq != robot.nq:
            raise InvalidInputError(f"bounds are for {self._limits.nq} joints, {robot.name} has {robot.nq}")
        super().__init__(robot.nq, feedback_gain)
        self.robot, self.scene = robot, scene
        self.world: CollisionWorld = scene.world(robot)
        self.influence_distance = _length(influence_distance)
        self.joint_limits = bool(joint_limits)
        self.lower, self.upper = self._limits.lower, self._limits.upper
        self.rule = rule
        self.needs_direction = rule == "direction"

    # -- construction -------------------------------------------------------------
    @classmethod
    def for_robot(cls, robot: Robot, **params: Any) -> ClearanceCost:
        """The cost for ``robot``; ``scene=`` is required (``make_cost(robot, "clearance", scene=...)``)."""
        if "scene" not in params:
            raise InvalidInputError(
                "the clearance cost needs a scene: make_cost(robot, 'clearance', scene=Scene([...])) "
                "(see powercube_snac.scenes)"
            )
        return cls(robot, **params)

    @classmethod
    def from_params(cls, nq: int, params: dict[str, Any]) -> ClearanceCost:
        """Rebuild a cost saved with :meth:`params`: the robot and the scene travel in them.

        Raises:
            InvalidInputError: Parameters of another shape, or for another number of joints.
        """
        if not isinstance(params.get("robot"), str) or not isinstance(params.get("scene"), str):
            raise InvalidInputError("saved clearance cost lacks its 'robot' and 'scene' JSON texts")
        try:
            source = RobotSource.from_json(params["robot"], _package_dirs())
            robot = Robot.from_urdf_string(
                source.urdf,
                source.tip,
                name=source.name,
                locked=dict(source.locked),
                srdf=source.srdf,
                package_dirs=source.package_dirs,
            )
        except URDFError as exc:
            raise InvalidInputError(f"saved clearance cost: its robot cannot be rebuilt ({exc})") from exc
        rest = {k: v for k, v in params.items() if k not in ("robot", "scene", "lower", "upper")}
        cost = cls(
            robot,
            Scene.from_json(params["scene"], "<saved clearance cost>"),
            lower=np.asarray(params["lower"], dtype=float),
            upper=np.asarray(params["upper"], dtype=float),
            **rest,
        )
        if cost.nq != nq:
            raise InvalidInputError(f"saved clearance cost has {cost.nq} joints, expected {nq}")
        return cost

    def params(self) -> dict[str, Any]:
        """Parameters that rebuild this cost; the robot and the scene as JSON texts."""
        source = self.robot.source
        if source is None:  # the world could not have been built without it
            raise CollisionModelError(f"robot {self.robot.name!r} has no URDF source to save")
        return {
            "robot": source.to_json(),
            "scene": self.scene.to_json(),
            "influence_distance": self.influence_distance,
            "joint_limits": self.joint_limits,
            "lower": self.lower.tolist(),
            "upper": self.upper.tolist(),
            "feedback_gain": self.feedback_gain,
            "rule": self.rule,
        }

    def in_scene(self, scene: Scene) -> ClearanceCost:
        """The same cost (influence distance, bounds, K, rule) among ``scene``'s obstacles."""
        return ClearanceCost(
            self.robot,
            scene,
            influence_distance=self.influence_distance,
            joint_limits=self.joint_limits,
            lower=self.lower,
            upper=self.upper,
            feedback_gain=self.feedback_gain,
            rule=self.rule,
        )

    def scene_free(self) -> Cost:
        """Its joint-limit part: Zghal's cost on the same bounds, K and rule (the quadratic if without).

        With an empty scene this cost's R is that cost's, bit for bit, so a critic
        trained for it is the critic of this cost without obstacles.
        """
        if self.joint_limits:
            return self._limits
        return QuadraticCost(self.nq, feedback_gain=self.feedback_gain)

    def admissible(self, robot: Robot, Q: np.ndarray) -> np.ndarray:
        """Strictly inside the bounds and at least d_s clear (``scenes.damper.SAFETY_DISTANCE``).

        Training episodes and experiment runs start from such configurations only:
        one that starts in contact has an infinite R that pins it there.
        """
        rows = self._rows(Q)
        inside = np.all((rows > self.lower) & (rows < self.upper), axis=-1)
        clear = np.array(
            [inside[k] and self.world.clearance(q) >= SAFETY_DISTANCE for k, q in enumerate(rows)]
        )
        return clear.reshape(np.shape(Q)[:-1])

    # -- the criterion ------------------------------------------------------------
    def joint_bounds(self, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
        """The cost's bounds (the robot's own limits unless given)."""
        return np.asarray(self.lower), np.asarray(self.upper)

    def clearance(self, q: np.ndarray) -> np.ndarray:
        """The scene's clearance [m] (smallest signed distance) at ``q`` of shape ``(..., nq)``."""
        Q = self._rows(q)
        out = np.array([self.world.clearance(row) for row in Q])
        return out.reshape(np.shape(q)[:-1])

    def criterion(self, q: np.ndarray) -> np.ndarray:
        """H(theta) = H_c (+ H_JL), over the last axis; ``inf`` in contact or past a bound."""
        Q = self._rows(q)
        H = np.empty(len(Q))
        for k, row in enumerate(Q):
            d = self.world.distances(row, within=self.influence_distance, check=False).distance
            H[k] = np.inf if np.any(d <= 0.0) else float(np.sum((self.influence_distance / d - 1.0) ** 2))
        if self.joint_limits:
            H = H + self._limits.criterion(Q)
        return H.reshape(np.shape(q)[:-1])

    def gradient(self, q: np.ndarray) -> np.ndarray:
        """dH/dtheta, shape of ``q``; pairs at or past contact are taken at 1e-3 d_i (see the class)."""
        Q = self._rows(q)
        G = np.empty_like(Q)
        d_i = self.influence_distance
        for k, row in enumerate(Q):
            found = self.world.distances(row, gradient=True, within=d_i, check=False)
            assert found.gradient is not None  # asked for
            d = np.maximum(found.distance, _FLOOR * d_i)
            G[k] = (-2.0 * (d_i / d - 1.0) * d_i / d**2) @ found.gradient
        if self.joint_limits:
            G = G + self._limits.gradient(Q)
        return G.reshape(np.shape(q))

    def _rows(self, q: np.ndarray) -> np.ndarray:
        Q = np.asarray(q, dtype=float)
        if Q.shape[-1:] != (self.nq,) or not np.isfinite(Q).all():
            raise InvalidInputError(
                f"configurations must be finite, of shape (..., {self.nq}), got {Q.shape}"
            )
        return Q.reshape(-1, self.nq)

    # -- R ------------------------------------------------------------------------
    def initial_state(self, batch: tuple[int, ...] = ()) -> np.ndarray | None:
        """No previous step: ``NaN`` per joint for the ``"previous"`` rule, else ``None``."""
        return np.full((*batch, self.nq), np.nan) if self.rule == "previous" else None

    def input_weights(self, q: np.ndarray, state: Any, direction: np.ndarray | None = None) -> InputWeights:
        """R(theta) by the cost's rule, and the state the next step needs (as :class:`JointLimitCost`)."""
        gradient = self.gradient(q)
        magnitude = np.abs(gradient)
        if self.rule == "always" or (self.needs_direction and direction is None):
            return InputWeights(1.0 + magnitude, None)
        if self.needs_direction:
            return InputWeights(np.where(np.asarray(direction) * gradient > 0.0, 1.0 + magnitude, 1.0), None)
        previous = np.full(np.shape(q), np.nan) if state is None else state
        growing = ~(magnitude < previous)  # NaN: the first step penalises every joint
        return InputWeights(np.where(growing, 1.0 + magnitude, 1.0), magnitude)

    def step_weights(self, q: np.ndarray, state: Any, direction: np.ndarray) -> InputWeights:
        """R for a step along ``direction`` (used by the ``"direction"`` rule)."""
        return self.input_weights(q, state, direction)

    def trajectory_cost(self, q: np.ndarray, e: np.ndarray, dq: np.ndarray) -> float:
        """Integral cost of a run; ``inf`` if it ever touches (clearance <= 0) or reaches a bound.

        Each step's R is that of its rule, the direction rule's from the step taken.
        """
        if len(q) and not bool(np.all(np.isfinite(self.criterion(np.asarray(q))))):
            return float("inf")
        state, total = self.initial_state(), 0.0
        for q_k, e_k, dq_k in zip(q, e, dq):
            R, state = self.step_weights(q_k, state, dq_k)
            total += self.stage_cost(e_k, dq_k, R)
        return total

    def smooth_weights(self, Q: np.ndarray, switch: float | str) -> SmoothWeights:
        """Not available: the optimum needs d sqrt(R)/dtheta, i.e. second derivatives of distances.

        Raises:
            InvalidInputError: Always (see docs/obstacles.md).
        """
        raise InvalidInputError(
            "the clearance cost has no smooth model of R for the optimum: it needs the second "
            "derivatives of the pair distances, which coal does not give and finite differences of "
            "piecewise distances would not make reliable; run the comparison with --no-optimal"
        )


def _length(value: object) -> float:
    try:
        return float(value)  # type: ignore[arg-type]
    except OverflowError:  # an integer beyond any float
        return np.inf


def _package_dirs() -> tuple[str, ...]:
    """Where ``package://`` meshes of a rebuilt robot are looked up: example-robot-data's share folder."""
    try:
        return (str(example_robot_data_path(".").parents[1]),)
    except URDFError:
        return ()
