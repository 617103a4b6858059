"""Numbers of the paper (SPEC sections 3, 4 and 6), in one place.

Everything the code uses as a default and everything the reports print as
"paper" comes from here, so a reader can check them against the paper once.
"""

from __future__ import annotations

from typing import Any

import numpy as np

#: Training and experiment cube, corners (0.2, -0.25, 0.0) and (0.7, 0.25, 0.3) [m].
CUBE_LOWER = np.array([0.2, -0.25, 0.0])
CUBE_UPPER = np.array([0.7, 0.25, 0.3])
#: Gaussian centres per axis (5 x 5 x 5 = 125 zones).
GRID = 5
#: Membership of a zone at its neighbour's centre stays below this.
NEIGHBOUR_MEMBERSHIP = 0.05

#: Feedback gains K of the two costs (Sections VI-A, VI-B).
K_QUADRATIC = 0.5
K_JOINT_LIMIT = 0.1
#: R = R_gain I of the quadratic cost.
R_GAIN = 1.0
#: theta_4 bound of the joint-limit runs, eq. (20) [rad].
THETA4_LIMIT = 1.25

#: Training (Section VI): targets, accuracy [m], step cap. (The paper's learning rate, 0.01,
#: moves the weights little in metres; training uses its own, see TrainingConfig.learning_rate.)
TRAINING_TARGETS = 500_000
EPSILON_E = 0.5e-3
N_MAX = 50

#: Fixed target of Figs. 3 and 11 [m].
FIXED_TARGET = np.array([0.4, 0.1, 0.2])
#: Positioning accuracy the paper reports [m].
ACCURACY = 0.1e-3

#: Ellipse of eq. (18): centre x, semi-axes, height [m], angular step per instant [rad].
ELLIPSE_CENTRE_X = 0.45
ELLIPSE_RADIUS = 0.15
ELLIPSE_Z = 0.15
ELLIPSE_RATE = 0.05
INSTANTS_PER_CYCLE = 126
SAMPLING_PERIOD = 0.2  # [s]
EPSILON_MAX = 0.01  # predicted-error tolerance of the per-instant iteration [m]

#: The paper's reported figures, keyed as the compare report's rows are.
FIGURES: dict[tuple[str, str], dict[str, Any]] = {
    ("fixed-target", "quadratic"): {"steps_to_0.1mm_median": 20},
    ("random-targets", "quadratic"): {
        "steps_to_0.1mm_median": 20,
        "error_after_10_steps_mm_median": 1.0,
    },
    ("fixed-target", "joint-limit"): {"steps_to_0.1mm_median": 50},
    ("random-targets", "joint-limit"): {"steps_to_0.1mm_median": 50},
    ("ellipse", "quadratic"): {
        "tracking_error_mm_max": 7.0,
        "iterations_per_instant_mean": 1.03,
        "theta4_range_rad": (1.04, 1.53),
    },
    ("ellipse", "joint-limit"): {
        "tracking_error_mm_max": 7.4,
        "iterations_per_instant_mean": 1.508,
    },
    ("stereo-ellipse", "quadratic"): {"tracking_error_mm_max": 14.0},
    ("stereo-ellipse", "joint-limit"): {"tracking_error_mm_max": 25.5},
}

#: Tables III and IV: mean time per operating point [us] (Core 2 Duo E7300, 2.66 GHz).
TABLE_III_US = {"snac": 32.14, "pinv": 40.94}  # means of the five runs
TABLE_IV_US = {"snac": 33.33, "pinv": 44.38}
