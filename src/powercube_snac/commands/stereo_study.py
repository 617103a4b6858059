"""Frozen against online critic on the stereo ellipse, over seeds and settings.

``python -m powercube_snac stereo-study`` prints, per cost and
seed, the tracking error (true tip) of the frozen ``snac`` and of
``snac-online`` through the Section VII loop, the reduction, the error per
lap and theta_4's range. Every figure of docs/stereo.md (Section VII) comes from
one such command; the options change one thing at a time (prediction,
learning rate, model-error scale, centroid noise, laps).
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..controllers import pretrained
from ..controllers.online import DEFAULT_LEARNING_RATE, OnlineSNAC
from ..exceptions import PowercubeSnacError
from ..experiments.records import ExperimentResult
from ..experiments.setup import THETA4, paper_setup
from ..experiments.stereo import LEARNING_TARGETS, PREDICTIONS, StereoSetup, stereo_ellipse
from ..robots.powercube import powercube
from ..robots.real_arm import DEFAULT_KINEMATIC_ERROR
from ..vision import default_rig
from ..vision.stereo import DEFAULT_NOISE_PX


@dataclass(frozen=True)
class Pair:
    """Frozen and online runs of one cost and seed."""

    cost: str
    seed: int
    frozen: ExperimentResult
    online: ExperimentResult

    @property
    def reduction(self) -> float:
        """1 - rms(online) / rms(frozen) of the tracking error."""
        return 1.0 - float(self.online.metrics["tracking_error_mm_rms"] or 0.0) / float(
            self.frozen.metrics["tracking_error_mm_rms"] or 1.0
        )


def lap_rms_mm(result: ExperimentResult, laps: int) -> list[float]:
    """The rms tracking error [mm] of each lap of 126 instants."""
    error = result.trajectories[0].error_norm[1:] * 1e3
    return [float(np.sqrt(np.mean(lap**2))) for lap in np.array_split(error, laps)]


def study(
    costs: Sequence[str], seeds: Sequence[int], setup: StereoSetup, *, cycles: int, learning_rate: float
) -> list[Pair]:
    """Run frozen and online SNAC for every cost and seed."""
    robot = powercube()
    pairs = []
    for name in costs:
        cost = paper_setup().cost(robot, name)
        for seed in seeds:
            frozen = stereo_ellipse(pretrained(name, robot), cost, setup=setup, seed=seed, cycles=cycles)
            adaptive = OnlineSNAC.from_snac(pretrained(name, robot), learning_rate=learning_rate)
            online = stereo_ellipse(adaptive, cost, setup=setup, seed=seed, cycles=cycles)
            pairs.append(Pair(name, seed, frozen, online))
    return pairs


def render(pairs: Sequence[Pair], cycles: int) -> str:
    """One line per cost and seed, then the range of reductions per cost."""
    lines = []
    watched = THETA4
    for p in pairs:
        f, o = p.frozen.metrics, p.online.metrics
        laps = "/".join(f"{v:.2f}" for v in lap_rms_mm(p.online, cycles))
        joint = watched.joint
        lines.append(
            f"{p.cost:11s} seed {p.seed}: frozen max {f['tracking_error_mm_max']:5.1f}"
            f" rms {f['tracking_error_mm_rms']:5.2f}"
            f" | online max {o['tracking_error_mm_max']:5.1f} rms {o['tracking_error_mm_rms']:5.2f}"
            f" (laps {laps})"
            f" | reduction {100 * p.reduction:4.0f} %"
            f" | {watched.label} ({o.joint_min_rad[joint]:.3f}, {o.joint_max_rad[joint]:.3f})"
            f" violations {o.limit_violations}"
            f" | updates {o.get('online_updates', 0)} refused {o.get('online_rejected', 0)}"
        )
    for cost in dict.fromkeys(p.cost for p in pairs):
        values = [100 * p.reduction for p in pairs if p.cost == cost]
        lines.append(
            f"{cost}: rms reduction {min(values):.0f} .. {max(values):.0f} % over {len(values)} seeds"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the study from the command line; returns the exit status."""
    parser = argparse.ArgumentParser(prog="python -m powercube_snac stereo-study", description=__doc__)
    parser.add_argument(
        "--costs", nargs="+", default=["quadratic", "joint-limit"], choices=["quadratic", "joint-limit"]
    )
    parser.add_argument("--seeds", nargs="+", type=int, default=[0, 1, 2, 3, 4])
    parser.add_argument("--cycles", type=int, default=1, help="laps of the ellipse [1]")
    parser.add_argument("--prediction", default="model", choices=PREDICTIONS)
    parser.add_argument("--learning-target", default="next", choices=LEARNING_TARGETS)
    parser.add_argument("--learning-rate", type=float, default=DEFAULT_LEARNING_RATE)
    parser.add_argument(
        "--error-scale", type=float, default=1.0, help="scale of the default kinematic error [1]"
    )
    parser.add_argument("--noise-px", type=float, default=DEFAULT_NOISE_PX, help="centroid noise [px]")
    parser.add_argument("--no-quantize", action="store_true", help="keep sub-pixel centroids")
    args = parser.parse_args(argv)
    try:
        setup = StereoSetup(
            rig=default_rig(noise_px=args.noise_px, quantize=not args.no_quantize),
            kinematic_error=DEFAULT_KINEMATIC_ERROR.scaled(args.error_scale),
            prediction=args.prediction,
            learning_target=args.learning_target,
        )
        pairs = study(args.costs, args.seeds, setup, cycles=args.cycles, learning_rate=args.learning_rate)
    except PowercubeSnacError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(render(pairs, args.cycles))
    return 0
