"""Pose tasks: the tool's position and orientation, for SNAC and a baseline (README "Pose tasks").

python examples/pose.py [--robot panda] [--targets 50000]
"""

from __future__ import annotations

import argparse

import numpy as np

import powercube_snac as ps
from powercube_snac.tasks import PoseTask, pose_targets

parser = argparse.ArgumentParser()
parser.add_argument("--robot", default="panda", help="an example-robot-data arm (or 'powercube')")
parser.add_argument("--targets", type=int, default=50_000, help="training budget of the pose critic")
args = parser.parse_args()

robot = ps.powercube() if args.robot == "powercube" else ps.robots.example_robot(args.robot)
snac = ps.train(robot, "quadratic", task="pose", targets=args.targets, seed=0, progress=False)
lower, upper = snac.critic.lower, snac.critic.upper  # the box the critic covers [m]

goal = pose_targets(robot, 1, lower, upper, seed=1)[0]  # a reachable pose, a pinocchio.SE3
T_d = goal.homogeneous  # a 4 x 4 transform works as well
baseline = ps.baselines.MinimumNorm(robot, task="pose")  # every baseline takes task=
start = robot.sample_configurations(1, lower, upper, seed=2)[0]
errors = PoseTask().errors(robot, start, goal)  # by measure: "position" [m], "orientation" [rad]
print(f"start: {1e3 * errors['position']:.3f} mm, {1e3 * errors['orientation']:.3f} mrad from the target")
for controller in (snac, baseline):
    q = start.copy()
    for _ in range(60):
        q = np.clip(q + controller.step(q, T_d), robot.lower, robot.upper)
    errors = PoseTask().errors(robot, q, T_d)
    position, angle = 1e3 * errors["position"], 1e3 * errors["orientation"]
    print(f"{controller.name} after 60 steps: {position:.3f} mm, {angle:.3f} mrad")
