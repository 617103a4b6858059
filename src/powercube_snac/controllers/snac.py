"""The SNAC controller: dtheta(k) = R^-1 J^T lambda_hat(k+1), eq. (13).

No pseudoinverse and no matrix inverse: R is diagonal, so R^-1 is a division.
The task (position or pose, :mod:`powercube_snac.tasks`) is the critic's: a pose
critic (6 x 6 zone weights) makes a controller whose ``step(q, T_d)`` takes a
4 x 4 homogeneous transform or a ``pinocchio.SE3``.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ..controller import Controller, CriticSource
from ..costs import Cost, cost_from_params
from ..critics import Critic, load_critic
from ..exceptions import CriticFileError, InvalidInputError, RobotMismatchError
from ..robots.robot import Robot
from ..safeguard import ClearanceSafeguard, LimitSafeguard
from ..scenes import Damper
from ..tasks import Task, as_task


class SNAC(Controller):
    """Single network adaptive critic redundancy resolution (Sections IV-V).

    Attributes:
        critic: The critic: a TS-fuzzy zone critic, or the fitted rpc critic (the pose default).
        cost: The cost whose R weighs the step.
        kernel: The hot-path backend (``powercube_snac.kernels``) computing each step.
        safeguard: Step limiter keeping joints inside the joint-limit cost's
            bounds (``None`` for the quadratic cost); ``safeguard.activations``
            counts the steps it shortened.
        clearance_safeguard: Under a cost with a scene, the step limiter keeping
            every close pair's velocity damper (``None`` otherwise, see
            :class:`~powercube_snac.safeguard.ClearanceSafeguard`).
        overshoot_guard: Whether steps are shortened where the linearised model
            says they overshoot (see ``__init__``).
        guard_activations: Steps the overshoot guard shortened so far.
        descent_fallback: Whether the guard replaces a step that does not reduce
            the linearised error (see ``__init__``).
        descent_fallbacks: Steps the guard took along R^-1 J^T e instead, as the
            critic's did not reduce the linearised error (see ``_shorten``).
    """

    name = "snac"
    reproduces_paper = True
    needs_critic = True

    def __init__(
        self,
        robot: Robot,
        critic: Critic,
        cost: Cost | None = None,
        *,
        safeguard: bool = True,
        kernel: str = "auto",
        overshoot_guard: bool = False,
        task: str | Task | dict[str, Any] | None = None,
        descent_fallback: bool = True,
        damper: Damper | None = None,
    ) -> None:
        """Create the controller.

        Args:
            robot: Robot model to plan on; must be the one the critic was trained for.
            critic: A zone critic, trained (or Riccati-initialised), or a fitted rpc critic
                (:mod:`powercube_snac.critic_rpc`); its task and step law are the controller's.
            cost: Cost to weigh the step with; by default the critic's own.
            safeguard: With a joint-limit cost, shorten the rare step that would
                cover more than half the way to a bound (see ``LimitSafeguard``).
            kernel: Backend of the step (``powercube_snac.kernels``): ``"auto"``
                (the compiled one if built), ``"numpy"`` or ``"compiled"``; all
                give the same steps to rounding.
            overshoot_guard: Scale the step of eq. (13) by
                alpha = min(1, e^T J dtheta / ||J dtheta||^2), the length that
                minimises the linearised error ||e - alpha J dtheta|| when it is
                below 1. It never lengthens or turns the step, and needs two dot
                products, no inverse. The critic's gain suits the R it was
                trained with; where R(theta) switches a joint to a far smaller
                weight the full step overshoots, and iterating it oscillates.
                A step that does not reduce the linearised error at all is
                replaced by the shortest-error step along R^-1 J^T e, unless
                ``descent_fallback`` is false.
            descent_fallback: With the guard, replace a step that does not reduce
                the linearised error (see ``_shorten``); without, such a step is
                taken as the critic gives it (:class:`OnlineSNAC` does so: the
                measured result of that step is what teaches its critic).
                On the pose task it acts on the 6-D error alike.
            task: If given, the task the critic must be for (a check: the task
                always comes from the critic); ``None`` accepts the critic's.
            damper: Settings of the clearance safeguard under a cost with a scene (and
                ``safeguard``), :class:`~powercube_snac.scenes.Damper` (``None``: its defaults).

        Raises:
            UnknownNameError: ``kernel`` is not a backend name.
            KernelNotBuiltError: ``kernel="compiled"`` but the extension was not built.
            InvalidInputError: ``kernel="compiled"`` for a task over 6-D.
            TaskMismatchError: ``task`` is not the critic's task.
        """
        if task is not None:
            critic.check_task(task)
        super().__init__(robot, kernel=kernel, task=critic.task)
        if critic.robot_identity and critic.robot_identity != robot.identity:
            raise RobotMismatchError(
                f"critic was trained for robot {critic.robot_name!r} (chain {critic.robot_identity}), "
                f"not for {robot.name!r} (chain {robot.identity}); train a critic for this robot"
            )
        cost = _critic_cost(robot, critic, cost)
        self.critic = critic
        self.cost = cost
        self.overshoot_guard = bool(overshoot_guard)
        self.descent_fallback = bool(descent_fallback)
        self.guard_activations = self.descent_fallbacks = 0
        self._guard = self.kernel.overshoot_guard
        self.safeguard, self.clearance_safeguard = _safeguards(
            robot, cost, safeguard, damper, self.kernel.name
        )
        self._law = critic.snac_law(robot, self.kernel, kernel)
        constant = cost.constant_R
        # A constant R is inverted once (eq. 13's R^-1); R(theta) is divided by, every step.
        self._inv_R = None if constant is None else 1.0 / np.asarray(constant, dtype=float)
        # R(theta) through the same backend where the cost has a kernel helper.
        self._weights = cost.weights_function(self.kernel)
        # The direction rule weighs the step by its own direction, J^T lambda_hat (R > 0 keeps its sign).
        self._needs_direction = cost.needs_direction
        self._ones = np.ones(robot.nq)
        self._cost_state: Any = None
        self.reset()

    @classmethod
    def trained(
        cls,
        cost: Cost,
        task: str | Task,
        critics: CriticSource | None,
        params: Mapping[str, float] | None = None,
    ) -> SNAC:
        """The SNAC ``critics`` gives for ``cost``, checked to solve ``task``.

        Raises:
            InvalidInputError: No ``critics``, a gain (the SNAC's are its cost's), or a
                SNAC of another task.
        """
        if params:
            raise InvalidInputError(
                f"{cls.name} takes no params (its gains are its cost's), got {dict(params)}"
            )
        if critics is None:
            raise InvalidInputError(
                f"{cls.name} needs trained critics: pass critics=, a function cost -> SNAC "
                "(e.g. lambda cost: ps.pretrained(cost.name))"
            )
        shipped, wanted = critics(cost), as_task(task)
        if shipped.task != wanted:
            raise InvalidInputError(
                f"the snac factory built a SNAC for the {shipped.task.name!r} task, but the "
                f"{wanted.name!r} task was asked for; give a factory of critics trained for it"
            )
        return shipped

    @classmethod
    def build(
        cls,
        robot: Robot,
        cost: Cost,
        *,
        task: str | Task = "position",
        critics: CriticSource | None = None,
        params: Mapping[str, float] | None = None,
    ) -> Controller:
        """The SNAC ``critics`` gives for ``cost`` (its gains are its cost's: no ``params``)."""
        return cls.trained(cost, task, critics, params)

    @classmethod
    def report_params(cls, cost: Cost, params: Mapping[str, float] | None = None) -> dict[str, Any]:
        """K and the cost's shape parameters (the joint bounds left out)."""
        shape = {k: v for k, v in cost.params().items() if k not in ("lower", "upper", "feedback_gain")}
        return {"K": cost.feedback_gain, **shape}

    def reset(self) -> None:
        """Forget the previous step (the joint-limit cost's |dH/dtheta| memory)."""
        self._cost_state = self.cost.initial_state()

    @property
    def cost_state(self) -> Any:
        """What the cost remembers of the previous step (``None`` if stateless)."""
        return self._cost_state

    def control_law(self, q: np.ndarray, x: np.ndarray, J: np.ndarray, x_d: np.ndarray) -> np.ndarray:
        """Dtheta = R^-1 J^T lambda_hat(x_c, K e), eq. (13), in one kernel call.

        The critic's step law (``critic.snac_law``): a zone critic's current
        weights (``FuzzyCritic.kernel_inputs``), a tip outside its box counted in
        ``critic.clamped_count``; an rpc critic's polynomial in M.
        """
        critic = self.critic
        R = None
        if self._inv_R is not None:
            dq, clamped = self._law(q, x, x_d, J, self._inv_R, True)
        elif self._needs_direction:
            u, clamped = self._law(q, x, x_d, J, self._ones, True)
            R, self._cost_state = self.cost.step_weights(q, self._cost_state, u)
            dq = u / R
        else:
            R, self._cost_state = self._weights(q, self._cost_state)
            dq, clamped = self._law(q, x, x_d, J, R, False)
        if self.overshoot_guard:
            dq = self._shorten(x, x_d, J, dq, R)
        if self.safeguard is not None:
            dq = self.safeguard(q, dq)
        if self.clearance_safeguard is not None:
            dq = self.clearance_safeguard(q, dq)
        if clamped:
            critic.clamped_count += 1
        return dq

    def _shorten(
        self, x: np.ndarray, x_d: np.ndarray, J: np.ndarray, dq: np.ndarray, R: np.ndarray | None
    ) -> np.ndarray:
        """The overshoot guard: ``dq`` scaled to the minimiser of the linearised error, if that is shorter.

        One kernel call (``Kernel.overshoot_guard``). Where ``dq`` does not
        reduce the linearised error at all (e^T J dq <= 0: the critic's costate
        is wrong for this configuration, see the docs page "Tracking any path", docs/tracking.md),
        no length of it helps; the step is then taken along R^-1 J^T e, which
        always reduces it (e^T J R^-1 J^T e = sum (J^T e)_i^2 / R_i > 0), at
        the length that minimises the linearised error: eq. (13) with the
        costate alpha e in place of lambda_hat (Jacobian transpose).
        """
        out = self._guard(x, x_d, J, dq)
        if out is None:
            if not self.descent_fallback:
                return dq
            self.descent_fallbacks += 1
            inverse_R = 1.0 / R if R is not None else self._inv_R
            return dq if inverse_R is None else _descent_step(x_d - x, J, inverse_R, dq)
        if out is not dq:
            self.guard_activations += 1
        return out

    # -- persistence ----------------------------------------------------------------
    def save(self, path: str | Path, *, key: bytes | str | None = None) -> Path:
        """Save the critic, its cost and the robot's identity to ``path`` (.npz, atomic).

        With a ``key``, the file is signed (:meth:`FuzzyCritic.save`).
        """
        self.critic.cost = {"name": self.cost.name, "params": self.cost.params()}
        self.critic.robot_identity = self.robot.identity
        self.critic.robot_name = self.robot.name
        return self.critic.save(path, key=key)

    @classmethod
    def load(cls, path: str | Path, robot: Robot, **kwargs: Any) -> SNAC:
        """Load a controller saved by :meth:`save` for ``robot``.

        Args:
            path: The ``.npz`` file.
            robot: The robot to attach; its ``identity`` must be the critic's.
            **kwargs: ``cost`` (by default the critic's own; must match it), ``safeguard``,
                ``kernel``, ``overshoot_guard``, ``task`` (if given, the task the
                critic must be for) and ``key`` (if given, the file must be signed
                with it).

        Raises:
            CriticFileError: Missing, corrupt, with cost parameters it cannot rebuild, or
                (with a ``key``) unsigned file.
            RobotMismatchError: The critic belongs to another robot, or to another cost.
            TaskMismatchError: The critic is for another task than ``task``.
        """
        if not isinstance(robot, Robot):
            raise InvalidInputError(f"robot must be a powercube_snac.Robot, got {type(robot).__name__}")
        task, key = kwargs.pop("task", None), kwargs.pop("key", None)
        critic = load_critic(path, robot_identity=robot.identity, task=task, key=key)
        if kwargs.get("cost") is None:
            try:
                kwargs["cost"] = _critic_cost(robot, critic, None)
            except InvalidInputError as exc:  # the file's cost parameters
                raise CriticFileError(str(path), f"invalid cost ({exc}); retrain it") from exc
        return cls(robot, critic, **kwargs)


class PaperSNAC(SNAC):
    """The shipped SNAC's critic run as the paper runs it (no overshoot guard), under its own name.

    The shipped joint-limit SNAC has the overshoot guard (docs/tracking.md, "Tracking any
    path"); this row shows the same critic without it, beside it.
    """

    name = "snac-paper"
    reproduces_paper = False

    @classmethod
    def build(
        cls,
        robot: Robot,
        cost: Cost,
        *,
        task: str | Task = "position",
        critics: CriticSource | None = None,
        params: Mapping[str, float] | None = None,
    ) -> Controller:
        """The critics' SNAC's critic and cost, without the overshoot guard."""
        shipped = cls.trained(cost, task, critics, params)
        return cls(robot, shipped.critic, shipped.cost, safeguard=shipped.safeguard is not None)

    @classmethod
    def duplicate_of(cls, cost: Cost, critics: CriticSource | None) -> str | None:
        """It is ``snac`` itself where the critics' SNAC has no overshoot guard."""
        if critics is not None and not critics(cost).overshoot_guard:
            return f"{cls.name} is the same controller as {SNAC.name} here"
        return None


def _critic_cost(robot: Robot, critic: Critic, cost: Cost | None) -> Cost:
    """The cost a SNAC weighs its step with: the critic's own, or ``cost`` if it is the same.

    Raises:
        RobotMismatchError: ``cost`` is for another arm, another cost, or other parameters.
    """
    if cost is None:
        if not critic.cost:
            raise InvalidInputError(
                "the critic carries no cost (an untrained or hand-made critic): pass the cost it is for, "
                "SNAC(robot, critic, cost)"
            )
        cost = cost_from_params(critic.cost["name"], robot.nq, critic.cost["params"])
    if cost.nq != robot.nq:
        raise RobotMismatchError(f"cost is for {cost.nq} joints, robot has {robot.nq}")
    if critic.cost and critic.cost.get("name") != cost.name and cost.scene_free() is not cost:
        # A cost with a scene runs a critic trained without it: the critic of its scene-free part.
        _critic_cost(robot, critic, cost.scene_free())
        return cost
    if critic.cost and critic.cost.get("name") != cost.name:
        raise RobotMismatchError(
            f"critic was trained for the {critic.cost.get('name')!r} cost, not {cost.name!r}; "
            "load the matching critic"
        )
    # Rebuilt so that files saved before a parameter existed compare with its default.
    trained = cost_from_params(cost.name, robot.nq, critic.cost["params"]).params() if critic.cost else None
    differing = _differing_params(trained, cost.params())
    if differing:
        raise RobotMismatchError(
            f"critic was trained for the {cost.name!r} cost with other parameters ("
            + "; ".join(f"{key}: trained {a}, given {b}" for key, a, b in differing)
            + "); load the critic trained for this cost, or pass cost=None to use the critic's own"
        )
    return cost


def _safeguards(
    robot: Robot, cost: Cost, enabled: bool, damper: Damper | None, kernel: str
) -> tuple[LimitSafeguard | None, ClearanceSafeguard | None]:
    """The limit safeguard under a cost with bounds, the clearance safeguard under one with a scene."""
    if not enabled:
        return None, None
    limits = LimitSafeguard(*cost.joint_bounds(robot), kernel=kernel) if cost.bounded else None
    scene = cost.scene
    return limits, None if scene is None else ClearanceSafeguard(scene.world(robot), damper, limits=limits)


def _descent_step(e: np.ndarray, J: np.ndarray, inverse_R: np.ndarray, dq: np.ndarray) -> np.ndarray:
    """The step alpha R^-1 J^T e, alpha = e^T J u / ||J u||^2 with u = R^-1 J^T e; ``dq`` if J^T e = 0."""
    u = (e @ J) * inverse_R
    moved = J @ u
    length_sq = float(moved @ moved)
    if not length_sq > 0.0:
        return dq
    return u * (float(e @ moved) / length_sq)


def _differing_params(
    trained: dict[str, Any] | None, given: dict[str, Any]
) -> list[tuple[str, object, object]]:
    """Cost parameters the critic was trained with that differ from the given cost's."""
    if not trained:
        return []
    out = []
    for key in sorted(set(trained) | set(given)):
        a, b = trained.get(key), given.get(key)
        if isinstance(a, str) or isinstance(b, str):
            same = a == b
            if not same:
                out.append((key, a, b))
            continue
        try:
            same = a is not None and b is not None and np.allclose(a, b, rtol=1e-9, atol=1e-12)
        except (TypeError, ValueError):  # different shapes or types
            same = False
        if not same:
            out.append((key, a, b))
    return out
