"""The Section V-C curriculum of a training run, in numbers: ``python -m powercube_snac curriculum``.

Training grows balls S_i = {x_d : ||x_d - x_f0|| < C_i} until they cover the cube
and moves on from a ball when the costate residual falls below epsilon_lambda (or,
here, after a cap of targets). The training report records every pass; this sums
them per ball: targets trained on, the share of episodes that reached
epsilon_e = 0.5 mm within N_max = 50 steps, the residual of the ball's last pass,
and why training left the ball. Without arguments it prints the shipped critics'
(read from their ``.npz`` info; nothing is retrained).
"""

from __future__ import annotations

import argparse
from collections.abc import Mapping, Sequence
from typing import Any, NamedTuple

from ..controllers import pretrained


class Ball(NamedTuple):
    """One ball of the curriculum.

    Attributes:
        zone: Its index, 1 = the smallest.
        radius: C_i [m].
        targets: Targets trained on in it.
        reached: Share of its episodes that reached epsilon_e.
        residual: Relative costate residual of its last pass.
        left_by: ``"residual"`` (below epsilon_lambda), ``"cap"`` (its target cap), or
            ``"last"`` (the final ball, trained until the budget ran out).
    """

    zone: int
    radius: float
    targets: int
    reached: float
    residual: float
    left_by: str


def curriculum(report: Mapping[str, Any]) -> list[Ball]:
    """Per ball, from a training report's JSON (``TrainingReport.to_json()``, or a critic's info)."""
    epsilon_lambda = float(report["config"]["epsilon_lambda"])
    zones: dict[int, list[Mapping[str, Any]]] = {}
    for entry in report["passes"]:
        zones.setdefault(int(entry["zone"]), []).append(entry)
    last = max(zones)
    balls = []
    for zone, passes in sorted(zones.items()):
        targets = sum(int(p["targets"]) for p in passes)
        reached = sum(float(p["reached"]) * int(p["targets"]) for p in passes) / targets
        residual = float(passes[-1]["residual"])
        left_by = "last" if zone == last else ("residual" if residual < epsilon_lambda else "cap")
        balls.append(Ball(zone, float(passes[0]["radius"]), targets, reached, residual, left_by))
    return balls


def describe(name: str, report: Mapping[str, Any]) -> str:
    """A plain-text table of a report's curriculum."""
    lines = [
        f"{name}: {report['episodes']} targets, {100 * float(report['reached']):.1f} % of episodes reached "
        f"epsilon_e = {1e3 * float(report['config']['epsilon_e']):g} mm within N_max = "
        f"{report['config']['n_max']} steps; costate residual {float(report['residual_before']):.3f} -> "
        f"{float(report['residual_after']):.3f} (held out)",
        "  ball  radius [m]  targets  reached  last residual  left by",
    ]
    for b in curriculum(report):
        lines.append(
            f"  {b.zone:4d}  {b.radius:10.3f}  {b.targets:7d}  {100 * b.reached:6.1f} %  {b.residual:13.3f}  "
            f"{b.left_by}"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Print the shipped critics' curricula (no options)."""
    argparse.ArgumentParser(prog="python -m powercube_snac curriculum", description=__doc__).parse_args(argv)
    for name in ("quadratic", "joint-limit"):
        print(describe(name, pretrained(name).critic.info["training"]))
    return 0
