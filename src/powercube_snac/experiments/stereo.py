"""Section VII in simulation: the ellipse tracked through stereo vision, with a mis-modelled arm.

Per 200 ms instant t_k (Section VI-A, steps 1-5, as in the paper's experiment):

1. The stereo pair measures the tip of the *real* arm: x_m(t_k) (projection,
   centroid noise, rounding, triangulation; :mod:`powercube_snac.vision`).
2. The controller iterates on its *nominal* kinematic model from theta(t_k)
   toward x_desired = x_d(t_{k+1}): the first iteration starts from the measured
   x_m(t_k) (fuzzifier input and error); later iterations use the model's
   prediction x_hat(theta) of the tip, until ||x_desired - x_hat|| < epsilon_max.
   ``prediction`` says what x_hat is:

   * ``"model"`` (default, the paper's procedure): the forward kinematic model,
     x_hat = FK(theta). The model's error then enters the stopping test.
   * ``"corrected"``: the model corrected by the offset measured at theta(t_k),
     x_hat = FK(theta) + (x_m(t_k) - FK(theta(t_k))), so the first iteration and
     its successors lie on one prediction.

3. The accumulated dtheta(t_k) = theta(k) - theta(0) is sent to the real arm
   (:mod:`powercube_snac.robots.real_arm`), which moves by it (clipped at its limits).
4. A controller that learns online (:class:`~powercube_snac.controllers.OnlineLearner`)
   is told the new measurement and the target it pursues next, x_d(t_{k+2}).

The tracking error is measured against the real arm's TRUE tip; the error the
cameras see is reported beside it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache, partial
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import paper
from ..columns import Column, Figure
from ..controller import Controller
from ..controllers.online import OnlineLearner
from ..costs import Cost
from ..exceptions import ExperimentNotApplicable, PowercubeSnacError, StepFailure, UnknownNameError
from ..robots.powercube import powercube
from ..robots.real_arm import DEFAULT_KINEMATIC_ERROR, KinematicError, real_powercube
from ..robots.robot import Robot
from ..vision import StereoRig, default_rig
from .common import move, timed_call
from .experiment import Experiment
from .metrics import StereoMetrics
from .paths import PAPER_ELLIPSE, EllipsePath, ellipse_start
from .records import ExperimentResult, Trajectory
from .tracking import (
    check_tracking,
    max_or_none,
    rms_or_none,
    tracking_columns,
    tracking_record,
    tracking_values,
)

if TYPE_CHECKING:
    from ..tasks import Task
    from .settings import Settings

#: What x_hat is during the iteration (module docstring).
PREDICTIONS = ("model", "corrected")
#: Which target an online learner's e(k+1) uses: the next instant's (what it acts on next) or the same.
LEARNING_TARGETS = ("next", "same")


@dataclass(frozen=True, eq=False)
class StereoSetup:
    """The rig, the real arm and how the measurement enters the iteration.

    Attributes:
        rig: The stereo pair (default: :func:`powercube_snac.vision.default_rig`).
        kinematic_error: How the real PowerCube differs from the model.
        prediction: ``"model"`` or ``"corrected"`` (module docstring).
        learning_target: ``"next"``: an online learner's e(k+1) is taken
            against x_d(t_{k+2}), the target it acts on from the measured state;
            ``"same"``: against x_d(t_{k+1}), as if the target stood still.
    """

    rig: StereoRig = field(default_factory=default_rig)
    kinematic_error: KinematicError = DEFAULT_KINEMATIC_ERROR
    prediction: str = "model"
    learning_target: str = "next"

    def __post_init__(self) -> None:
        """Check the names."""
        if self.prediction not in PREDICTIONS:
            raise UnknownNameError("prediction", self.prediction, PREDICTIONS)
        if self.learning_target not in LEARNING_TARGETS:
            raise UnknownNameError("learning target", self.learning_target, LEARNING_TARGETS)

    def real_arm(self) -> Robot:
        """The simulated real PowerCube (built once per kinematic error)."""
        return _real_arm(self.kinematic_error)

    def nominal_arm(self) -> Robot:
        """The model the real arm perturbs, the only arm this setup can simulate: the PowerCube."""
        return _nominal_arm()

    def to_json(self) -> dict[str, Any]:
        """The setup in plain JSON types (mm, deg, px)."""
        cameras = [
            {
                "name": c.name,
                "position_m": c.position.tolist(),
                "rotation_world_to_camera": c.rotation.tolist(),
                "focal_px": list(c.focal_px),
                "principal_px": list(c.principal_px),
                "image_px": [c.width, c.height],
            }
            for c in self.rig.cameras
        ]
        return {
            "cameras": cameras,
            "noise_px": self.rig.noise_px,
            "quantize": self.rig.quantize,
            "kinematic_error": self.kinematic_error.to_json(),
            "prediction": self.prediction,
            "learning_target": self.learning_target,
            "sampling_period_s": paper.SAMPLING_PERIOD,
        }


@lru_cache(maxsize=1)
def _nominal_arm() -> Robot:
    return powercube()


@lru_cache(maxsize=8)
def _real_arm(error: KinematicError) -> Robot:
    return real_powercube(error)


@dataclass(frozen=True)
class StereoTrajectory(Trajectory):
    """A :class:`Trajectory` (``x`` = TRUE tip of the real arm) plus what the cameras saw.

    Attributes:
        measured: Triangulated tip x_m(t_k) [m], ``(T+1, 3)``.
        pixels: Measured centroids [px], ``(T+1, 2, 2)``: instant, camera (left, right), (u, v).
        desired_pixels: Exact projections of x_d(t_k) [px], ``(T+1, 2, 2)``.
        model_x: The model's tip FK(theta(t_k)) at the same encoder angles [m], ``(T+1, 3)``.
    """

    measured: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))
    pixels: np.ndarray = field(default_factory=lambda: np.empty((0, 2, 2)))
    desired_pixels: np.ndarray = field(default_factory=lambda: np.empty((0, 2, 2)))
    model_x: np.ndarray = field(default_factory=lambda: np.empty((0, 3)))

    @property
    def camera_error_norm(self) -> np.ndarray:
        """||x_d - x_m|| [m], the error the cameras report, ``(T+1,)``."""
        return np.linalg.norm(self.x_d - self.measured, axis=1)


def iterate_measured(
    controller: Controller,
    q: np.ndarray,
    x_measured: np.ndarray,
    x_desired: np.ndarray,
    offset: np.ndarray,
    *,
    epsilon_max: float,
    max_iterations: int,
    times: list[float],
) -> tuple[np.ndarray, int, bool]:
    """Step 2 of the module docstring: iterate on the model from the measured tip.

    Args:
        controller: Any controller; it plans on ``controller.robot`` (the model).
        q: Encoder configuration theta(t_k) [rad].
        x_measured: Measured tip x_m(t_k) [m], the first iteration's tip.
        x_desired: x_d(t_{k+1}) [m].
        offset: Added to the model's FK for the later iterations and the stopping
            test [m] (zero for ``"model"``, the measured offset for ``"corrected"``).
        epsilon_max: Tolerance on the predicted error [m].
        max_iterations: Cap of iterations.
        times: Wall times of the controller calls [us] (appended to).

    Returns:
        ``(theta, iterations, converged)``.
    """
    robot = controller.robot
    theta, x_hat = q, x_measured
    for iteration in range(1, max_iterations + 1):
        x_model, J = robot.kinematics(theta, check=False)
        if iteration > 1:
            x_hat = x_model + offset
        law = partial(controller.control_law, theta, x_hat, J, x_desired)
        theta = move(robot, theta, timed_call(law, times))
        if float(np.linalg.norm(x_desired - robot.position(theta, check=False) - offset)) < epsilon_max:
            return theta, iteration, True
    return theta, max_iterations, False


def run_stereo_ellipse(
    controller: Controller,
    cost: Cost,
    q0: np.ndarray,
    *,
    setup: StereoSetup,
    seed: int = 0,
    path: EllipsePath = PAPER_ELLIPSE,
    cycles: int = 1,
    epsilon_max: float = paper.EPSILON_MAX,
    max_iterations: int = 50,
) -> tuple[StereoTrajectory, np.ndarray]:
    """Track ``cycles`` cycles of the ellipse with the real arm seen by the rig.

    Args:
        controller: Any controller, planning on the nominal model.
        cost: Cost of the run.
        q0: Encoder configuration at t_0 [rad].
        setup: Rig, real arm, prediction.
        seed: Seed of the centroid noise (the same for every controller).
        path: The ellipse.
        cycles: Cycles of 126 instants.
        epsilon_max: Predicted-error tolerance of the iteration [m].
        max_iterations: Cap of iterations per instant.

    Returns:
        The trajectory (one row per instant) and, per instant, whether the iteration converged.
    """
    check_tracking(cycles, epsilon_max, max_iterations)
    model, real, rig = controller.robot, setup.real_arm(), setup.rig
    if real.nq != model.nq:
        raise ExperimentNotApplicable(f"the real arm has {real.nq} joints, the model {model.nq}")
    learner = controller if isinstance(controller, OnlineLearner) else None
    rng = np.random.default_rng(seed)
    controller.reset()
    instants = int(cycles) * path.instants_per_cycle
    x_d = path.point(np.arange(instants + 2))
    q = np.array(q0, dtype=float)
    x_true = real.position(q)
    seen = rig.measure(x_true, rng)
    log = _StereoLog(q, x_true, seen.position, seen.pixels, model.position(q))
    for k in range(instants):
        offset = seen.position - log.model_x[-1] if setup.prediction == "corrected" else np.zeros(3)
        try:
            theta, count, ok = iterate_measured(
                controller,
                q,
                seen.position,
                x_d[k + 1],
                offset,
                epsilon_max=epsilon_max,
                max_iterations=max_iterations,
                times=log.times,
            )
        except StepFailure as exc:
            log.failure = str(exc)
            break
        q_next = move(real, q, theta - q)
        x_true = real.position(q_next)
        try:
            seen = rig.measure(x_true, rng)
        except PowercubeSnacError as exc:  # the marker left an image
            log.failure = f"{type(exc).__name__}: {exc}"
            break
        if learner is not None:
            learner.observe(seen.position, x_d[k + 2] if setup.learning_target == "next" else x_d[k + 1])
        log.add(q, q_next, x_true, seen.position, seen.pixels, model.position(q_next), count, ok)
        q = q_next
    return log.trajectory(cost, x_d, rig), np.array(log.converged, dtype=bool)


class _StereoLog:
    """What a stereo run records instant by instant: encoders, true, measured and model tips."""

    def __init__(
        self, q: np.ndarray, x_true: np.ndarray, measured: np.ndarray, pixels: np.ndarray, model_x: np.ndarray
    ) -> None:
        self.Q, self.X, self.M, self.P, self.model_x = [q], [x_true], [measured], [pixels], [model_x]
        self.DQ: list[np.ndarray] = []
        self.iterations: list[int] = []
        self.converged: list[bool] = []
        self.times: list[float] = []
        self.failure: str | None = None

    def add(
        self,
        q: np.ndarray,
        q_next: np.ndarray,
        x_true: np.ndarray,
        measured: np.ndarray,
        pixels: np.ndarray,
        model_x: np.ndarray,
        iterations: int,
        converged: bool,
    ) -> None:
        """One instant: the arm moved from ``q`` to ``q_next`` and was seen at ``measured``."""
        self.DQ.append(q_next - q)
        self.Q.append(q_next)
        self.X.append(x_true)
        self.M.append(measured)
        self.P.append(pixels)
        self.model_x.append(model_x)
        self.iterations.append(iterations)
        self.converged.append(converged)

    def trajectory(self, cost: Cost, x_d: np.ndarray, rig: StereoRig) -> StereoTrajectory:
        """The run as a :class:`StereoTrajectory`, charged for its steps against the true tip."""
        record = tracking_record(
            cost, self.Q, self.X, self.DQ, x_d, self.times, self.iterations, self.failure
        )
        return StereoTrajectory(
            **record,
            measured=np.array(self.M),
            pixels=np.array(self.P),
            desired_pixels=np.array([rig.project(x) for x in record["x_d"]]),
            model_x=np.array(self.model_x),
        )


def stereo_ellipse(
    controller: Controller,
    cost: Cost,
    *,
    setup: StereoSetup | None = None,
    seed: int = 0,
    path: EllipsePath = PAPER_ELLIPSE,
    start: object = None,
    cycles: int = 1,
    epsilon_max: float = paper.EPSILON_MAX,
    max_iterations: int = 50,
) -> ExperimentResult:
    """The experiment of Section VII (Figs. 21-29) in simulation, as SPEC section 8 metrics.

    Args:
        controller: Any controller built on the nominal PowerCube.
        cost: Cost of the run.
        setup: Rig, real arm and prediction; :class:`StereoSetup` defaults if omitted.
        seed: Seed of the centroid noise.
        path: The ellipse, eq. (18) by default.
        start: Encoder configuration at t_0; :func:`ellipse_start` (the model's IK) by default.
        cycles: Cycles of 126 instants.
        epsilon_max: Predicted-error tolerance of the iteration [m].
        max_iterations: Cap of iterations per instant.

    Raises:
        ExperimentNotApplicable: The controller's robot is not the PowerCube
            (the real arm is the perturbed PowerCube DH table).
    """
    robot = controller.robot
    setup = StereoSetup() if setup is None else setup
    if robot.identity != setup.nominal_arm().identity:
        raise ExperimentNotApplicable(
            f"stereo-ellipse simulates the real arm as the perturbed DH table of "
            f"{setup.nominal_arm().name!r}; {robot.name!r} is another chain. "
            "Run it on that arm (for the PowerCube: no --urdf)"
        )
    q0 = ellipse_start(robot, path) if start is None else robot.check_configuration(start)
    trajectory, converged = run_stereo_ellipse(
        controller,
        cost,
        q0,
        setup=setup,
        seed=seed,
        path=path,
        cycles=cycles,
        epsilon_max=epsilon_max,
        max_iterations=max_iterations,
    )
    camera_mm = trajectory.camera_error_norm[1:] * 1e3
    vision_mm = np.linalg.norm(trajectory.measured - trajectory.x, axis=1) * 1e3
    model_mm = np.linalg.norm(trajectory.x - trajectory.model_x, axis=1) * 1e3
    metrics = StereoMetrics(
        camera_tracking_error_mm_max=max_or_none(camera_mm),
        camera_tracking_error_mm_rms=rms_or_none(camera_mm),
        vision_error_mm_rms=rms_or_none(vision_mm),
        model_error_mm_max=max_or_none(model_mm),
        prediction=setup.prediction,
        online_updates=int(getattr(controller, "updates", 0)),
        online_rejected=int(getattr(controller, "rejected", 0)),
        **tracking_values(controller, cost, trajectory, converged, max_iterations),
    )
    return ExperimentResult("stereo-ellipse", cost.name, controller.name, (trajectory,), metrics)


def stereo_columns(task: Task) -> list[Column]:
    """Tracking against the true tip, then what the cameras saw and the model's error."""
    tracking = tracking_columns(task)
    return [
        *tracking[:3],
        Figure("camera rms [mm]", "camera_tracking_error_mm_rms"),
        Figure("vision rms [mm]", "vision_error_mm_rms"),
        Figure("model error max [mm]", "model_error_mm_max"),
        *tracking[3:],
    ]


def _run_stereo(controller: Controller, cost: Cost, s: Settings) -> ExperimentResult:
    return stereo_ellipse(
        controller, cost, setup=s.stereo, seed=s.seed, path=s.ellipse, start=s.ellipse_start, cycles=s.cycles
    )


#: Section VII in simulation: the ellipse through stereo vision, with a mis-modelled arm.
STEREO_ELLIPSE = Experiment(
    "stereo-ellipse",
    _run_stereo,
    stereo_columns,
    tasks=("position",),
    plots=("stereo-vision", "stereo-errors", "watched-joint"),
    measures=True,
)
