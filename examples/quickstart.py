"""The README's first library example: the PowerCube, a shipped critic and a baseline.

python examples/quickstart.py
"""

from __future__ import annotations

import numpy as np

import powercube_snac as ps

robot = ps.powercube()  # the Table I/II arm
x, J = robot.kinematics(np.zeros(robot.nq))  # (3,), (3, 7): world frame, world-aligned

snac = ps.pretrained("quadratic")  # shipped critic (500 000 training targets)
x_d = [0.4, 0.1, 0.2]  # the paper's fixed target [m]
q = robot.sample_configurations(1, ps.paper.CUBE_LOWER, ps.paper.CUBE_UPPER, seed=0)[0]
errors = []
for _ in range(60):
    q = np.clip(q + snac.step(q, x_d), robot.lower, robot.upper)  # the arm stops at its limits
    errors.append(1e3 * np.linalg.norm(robot.position(q) - x_d))

baseline = ps.baselines.MinimumNorm(robot)  # every controller has the same step(q, x_d)

print(f"tip at q = 0: {x.tolist()} m, J is {J.shape[0]} x {J.shape[1]}")
after = " ".join(f"{errors[k - 1]:.4f}" for k in (10, 20, 40, 60))
print(f"SNAC error [mm] after 10, 20, 40, 60 steps: {after}")
print(f"minimum-norm step there: {np.round(baseline.step(q, x_d), 6).tolist()}")
