"""powercube-snac: single network adaptive critic redundancy resolution.

>>> import powercube_snac as ps
>>> robot = ps.powercube()
>>> x, J = robot.kinematics([0.0] * robot.nq)
"""

from __future__ import annotations

from . import baselines, comparison, controllers, costs, experiments, optimal, paper, scenes, tasks, training
from . import robots as robots  # ps.robots: explicit re-export
from .controller import Controller
from .controllers import CONTROLLERS, SNAC, OnlineSNAC, make_controller, pretrained
from .costs import COSTS, ClearanceCost, Cost, JointLimitCost, QuadraticCost, make_cost
from .critic import FuzzyCritic, riccati_weights
from .critic_rpc import RpcCritic
from .critics import CRITIC_KINDS, load_critic
from .exceptions import (
    BenchmarkFileError,
    ClusterError,
    CollisionModelError,
    ComparisonFileError,
    ConcurrentUseError,
    CriticFileError,
    EngineNotInstalledError,
    EngineWarning,
    ExperimentNotApplicable,
    FrameNotFound,
    InvalidInputError,
    JobInputError,
    JointLimitError,
    KernelNotBuiltError,
    NotRedundantError,
    PeerDependencyError,
    PowercubeSnacError,
    ResultStoreError,
    RobotMismatchError,
    SceneError,
    SolverError,
    SolverNotFound,
    StepFailure,
    TableFileError,
    TaskMismatchError,
    TipFrameError,
    TrainingDivergedError,
    TrainingWarning,
    UnknownNameError,
    URDFError,
    ViewerDependencyError,
    VisionError,
    WorkspaceError,
)
from .experiments import EXPERIMENTS, Setup, paper_setup
from .kernels import KERNELS, make_kernel
from .robots.powercube import joint_limit_bounds, powercube, powercube_urdf
from .robots.robot import Robot
from .safeguard import LimitSafeguard
from .tasks import TASKS, PoseTask, PositionTask, Task, make_task
from .training.loop import train

__version__ = "0.1.0"

__all__ = [
    "CONTROLLERS",
    "COSTS",
    "CRITIC_KINDS",
    "EXPERIMENTS",
    "KERNELS",
    "SNAC",
    "TASKS",
    "BenchmarkFileError",
    "ClearanceCost",
    "ClusterError",
    "CollisionModelError",
    "ComparisonFileError",
    "ConcurrentUseError",
    "Controller",
    "Cost",
    "CriticFileError",
    "EngineNotInstalledError",
    "EngineWarning",
    "ExperimentNotApplicable",
    "FrameNotFound",
    "FuzzyCritic",
    "InvalidInputError",
    "JobInputError",
    "JointLimitCost",
    "JointLimitError",
    "KernelNotBuiltError",
    "LimitSafeguard",
    "NotRedundantError",
    "OnlineSNAC",
    "PeerDependencyError",
    "PoseTask",
    "PositionTask",
    "PowercubeSnacError",
    "QuadraticCost",
    "ResultStoreError",
    "Robot",
    "RobotMismatchError",
    "RpcCritic",
    "SceneError",
    "Setup",
    "SolverError",
    "SolverNotFound",
    "StepFailure",
    "TableFileError",
    "Task",
    "TaskMismatchError",
    "TipFrameError",
    "TrainingDivergedError",
    "TrainingWarning",
    "URDFError",
    "UnknownNameError",
    "ViewerDependencyError",
    "VisionError",
    "WorkspaceError",
    "baselines",
    "comparison",
    "controllers",
    "costs",
    "experiments",
    "joint_limit_bounds",
    "load_critic",
    "make_controller",
    "make_cost",
    "make_kernel",
    "make_task",
    "optimal",
    "paper",
    "paper_setup",
    "powercube",
    "powercube_urdf",
    "pretrained",
    "riccati_weights",
    "robots",
    "scenes",
    "tasks",
    "train",
    "training",
]
