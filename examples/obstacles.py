"""Obstacles and self-collision: a scene, the clearance, and the checks of the README's table.

    python examples/obstacles.py [--configurations 200] [--snac] [--json FILE]

Builds the PowerCube among four obstacles with self-collision, prints its
clearance, then checks (on seeded random configurations) the distances and
witness points against MuJoCo's ``mj_geomDistance``, the gradients against
central differences, and how far the Panda's capsules fall below its meshes.
With ``--snac``, tiny critics of the joint-limit and the clearance cost run
past a ball from collision-free starts. With ``--json``, the figures are also
written as a table file (``powercube_snac.tables``): the obstacles page shows
``docs/results/obstacle-checks.json``, written by
``python examples/obstacles.py --snac --json docs/results/obstacle-checks.json``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

import powercube_snac as ps
from powercube_snac.scenes import Box, Capsule, CollisionWorld, Plane, Scene, Sphere
from powercube_snac.scenes.mujoco_twin import mujoco_distances
from powercube_snac.tables import Column, Table, write_tables

SCENE = Scene(
    [
        Sphere(center=(0.35, 0.15, 0.55), radius=0.06, name="ball"),
        Box(center=(0.3, -0.3, 0.4), size=(0.1, 0.2, 0.3), rpy=(0.1, 0.2, 0.3), name="crate"),
        Capsule(start=(-0.3, 0.3, 0.2), end=(-0.2, 0.4, 0.7), radius=0.04, name="pole"),
        Plane(point=(0.0, 0.0, -0.08), normal=(0.1, 0.05, 1.0), name="floor"),
    ],
    self_collision=True,
)


def against_mujoco(world: CollisionWorld, Q: np.ndarray) -> list[tuple[str, float]]:
    """Largest differences from MuJoCo: distances (separated, penetrating) and obstacle witness points."""
    separated, penetrating, points, counts = 0.0, 0.0, 0.0, [0, 0]
    for q in Q:
        found = world.distances(q)
        distance, fromto = mujoco_distances(world, q)
        error, apart = np.abs(found.distance - distance), found.distance > 0
        separated = max(separated, float(error[apart].max(initial=0.0)))
        penetrating = max(penetrating, float(error[~apart].max(initial=0.0)))
        kept = apart & np.array([p.kind == "obstacle" for p in found.pairs])
        gap = np.abs(np.hstack([found.point_first, found.point_second]) - fromto)[kept]
        points = max(points, float(gap.max(initial=0.0)))
        counts[0], counts[1] = counts[0] + int(apart.sum()), counts[1] + int((~apart).sum())
    print(f"vs MuJoCo: distances of {counts[0]} separated pairs within {separated:.1e} m,")
    print(f"  penetration depths of {counts[1]} pairs within {penetrating:.1e} m,")
    print(f"  witness points of separated obstacle pairs within {points:.1e} m")
    return [
        (f"distances vs MuJoCo `mj_geomDistance`, {counts[0]} separated pairs [m]", separated),
        (f"penetration depths vs MuJoCo, {counts[1]} pairs [m]", penetrating),
        ("witness points vs MuJoCo, separated obstacle pairs (every kind vs box and cylinder) [m]", points),
    ]


def central_differences(world: CollisionWorld, q: np.ndarray, step: float) -> np.ndarray:
    """(d(q + step e_j) - d(q - step e_j)) / (2 step) for every pair and joint, ``(P, nq)``."""
    columns = []
    for e in np.eye(len(q)):
        up, down = world.distances(q + step * e).distance, world.distances(q - step * e).distance
        columns.append((up - down) / (2 * step))
    return np.stack(columns, axis=1)


def against_differences(world: CollisionWorld, Q: np.ndarray, h: float = 1e-6) -> tuple[str, float]:
    """Largest gradient error against central differences, where the nearest features do not switch."""
    worst, checked, total = 0.0, 0, 0
    for q in Q:
        found = world.distances(q, gradient=True)
        assert found.gradient is not None
        numeric = {step: central_differences(world, q, step) for step in (h, h / 2)}
        smooth = (found.distance > 0) & (np.abs(numeric[h] - numeric[h / 2]).max(axis=1) < 1e-4)
        worst = max(worst, float(np.abs(found.gradient[smooth] - numeric[h][smooth]).max(initial=0.0)))
        checked, total = checked + int(smooth.sum()), total + len(smooth)
    print(f"gradient vs central differences (h = {h:g} rad): {checked} of {total} pairs,", end=" ")
    print(f"within {worst:.1e} m/rad")
    what = f"gradient vs central differences (h = {h:g} rad), {checked} of {total} pair-configurations"
    return f"{what} (the others switch features within ±h) [m/rad]", worst


def panda_capsules(Q: np.ndarray) -> dict[str, float]:
    """How much closer the Panda's capsules are than its meshes (pairs outside the meshes)."""
    panda = ps.robots.example_robot("panda")
    capsules = Scene(SCENE.obstacles[:3], self_collision=True).world(panda)
    meshes = Scene(SCENE.obstacles[:3], self_collision=True, meshes="mesh").world(panda)
    gaps, lowest = [], []
    for q in Q:
        mesh, capsule = meshes.distances(q).distance, capsules.distances(q).distance
        gaps.append((mesh - capsule)[mesh > 0])
        lowest.append(mesh.min() - capsule.min())
    every = np.concatenate(gaps)
    median, largest = 1e3 * np.median(every), 1e3 * every.max()
    print(f"Panda capsules below the meshes: median {median:.1f} mm, at most {largest:.1f} mm;")
    print(f"  its clearance below the meshes': median {1e3 * np.median(lowest):.1f} mm")
    return {
        "capsule_median_mm": round(float(median), 1),
        "capsule_max_mm": round(float(largest), 1),
        "capsule_clearance_median_mm": round(float(1e3 * np.median(lowest)), 1),
    }


def snac_runs(centre: tuple[float, float, float], targets: int = 300, runs: int = 20) -> tuple[object, ...]:
    """Tiny SNAC critics, joint-limit and clearance cost, from collision-free starts past a ball."""
    robot, box = ps.powercube(), ps.paper_setup().box
    scene = Scene([Sphere(center=centre, radius=0.06)])
    clearance = ps.make_cost(robot, "clearance", scene=scene)
    starts = robot.sample_configurations(500, *box, seed=5)
    inside = float(np.mean([scene.clearance(robot, q) <= 0 for q in starts]))
    print(f"ball at {centre}: {100 * inside:.0f} % of the box's configurations collide with it")
    budget = {"targets": targets, "pool": targets, "held_out": 50, "targets_per_pass": 100, "progress": False}
    rng = np.random.default_rng(6)
    free = [q for q in starts if scene.clearance(robot, q) > 0][:runs]
    goals = rng.uniform(*box, size=(runs, 3))
    row: list[object] = [str(centre), 100 * inside]
    for cost in (ps.make_cost(robot, "joint-limit"), clearance):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ps.TrainingWarning)
            snac = ps.train(robot, cost, cube=box, seed=0, **budget)
        hits = reached = 0
        for q, goal in zip(free, goals):
            snac.reset()
            lowest = np.inf
            for _ in range(200):
                q = np.clip(q + snac.step(q, goal), robot.lower, robot.upper)
                lowest = min(lowest, scene.clearance(robot, q))
            hits += lowest <= 0
            reached += np.linalg.norm(robot.position(q) - goal) < 0.01
        print(f"  {cost.name} critic: {hits} of {runs} runs enter the ball, {reached} end within 10 mm")
        row += [int(hits), int(reached)]
    return tuple(row)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--configurations", type=int, default=200, help="seeded configurations [200]")
    parser.add_argument("--snac", action="store_true", help="also train tiny SNAC critics (about a minute)")
    parser.add_argument("--json", type=Path, help="also write the figures here, as a table file")
    args = parser.parse_args()
    robot = ps.powercube()
    world = SCENE.world(robot)
    geometry = world.geometry
    shapes, pairs = len(geometry.names), len(geometry.self_pairs)
    print(f"{robot.name}: {shapes} shapes, {pairs} self pairs, {len(world.pairs)} pairs in the scene")
    print(f"clearance at q = 0: {SCENE.clearance(robot, np.zeros(robot.nq)):.4f} m")
    with tempfile.TemporaryDirectory() as folder:
        assert Scene.load(SCENE.save(Path(folder) / "scene.json")) == SCENE
    rng = np.random.default_rng(11)
    Q = rng.uniform(robot.lower, robot.upper, size=(args.configurations, robot.nq))
    checks = against_mujoco(world, Q)
    checks.append(against_differences(world, Q[: max(1, args.configurations // 5)]))
    panda = ps.robots.example_robot("panda")
    rng = np.random.default_rng(1)
    figures = panda_capsules(rng.uniform(panda.lower, panda.upper, size=(args.configurations, panda.nq)))
    tables = {"checks": Table((Column("check"), Column("largest difference", ".1e")), tuple(checks))}
    if args.snac:
        rows = [snac_runs(centre) for centre in ((0.55, -0.3, 0.45), (0.45, 0.1, 0.35))]
        columns = [Column("ball at"), Column("box configurations in collision [%]", ".0f")]
        for cost in ("joint-limit", "clearance"):
            columns += [Column(f"{cost} critic: runs into the ball"), Column(f"{cost} critic: within 10 mm")]
        tables["first-stage"] = Table(tuple(columns), tuple(rows))
    if args.json:
        command = " ".join(["python examples/obstacles.py", *sys.argv[1:]])
        figures["configurations"] = args.configurations
        write_tables(args.json, command, tables, figures)


if __name__ == "__main__":
    main()
