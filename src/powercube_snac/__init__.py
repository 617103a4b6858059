"""powercube-snac: single network adaptive critic redundancy resolution.

>>> import powercube_snac as ps
>>> robot = ps.powercube()
>>> x, J = robot.kinematics([0.0] * robot.nq)
"""

from __future__ import annotations

from . import baselines, paper
from . import robots as robots  # ps.robots, ps.workspace: explicit re-exports
from . import workspace as workspace
from .controller import Controller, LimitSafeguard
from .costs import Cost, JointLimitCost, QuadraticCost
from .critic import FuzzyCritic, riccati_weights
from .exceptions import (
    BenchmarkFileError,
    CriticFileError,
    FrameNotFound,
    InvalidInputError,
    JointLimitError,
    KernelNotBuiltError,
    NotRedundantError,
    PowercubeSnacError,
    RobotMismatchError,
    SolverError,
    SolverNotFound,
    TrainingDivergedError,
    UnknownNameError,
    URDFError,
    WorkspaceError,
)
from .powercube import joint_limit_bounds, powercube, powercube_urdf
from .robot import Robot
from .snac import SNAC, pretrained
from .training import train

__version__ = "0.1.0"

__all__ = [
    "SNAC",
    "BenchmarkFileError",
    "Controller",
    "Cost",
    "CriticFileError",
    "FrameNotFound",
    "FuzzyCritic",
    "InvalidInputError",
    "JointLimitCost",
    "JointLimitError",
    "KernelNotBuiltError",
    "LimitSafeguard",
    "NotRedundantError",
    "PowercubeSnacError",
    "QuadraticCost",
    "Robot",
    "RobotMismatchError",
    "SolverError",
    "SolverNotFound",
    "TrainingDivergedError",
    "URDFError",
    "UnknownNameError",
    "WorkspaceError",
    "baselines",
    "joint_limit_bounds",
    "paper",
    "powercube",
    "powercube_urdf",
    "pretrained",
    "riccati_weights",
    "train",
]
