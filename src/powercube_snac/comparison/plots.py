"""Figures of a comparison (matplotlib, written as PNG files).

Each experiment names its figures (:attr:`Experiment.plots
<powercube_snac.experiments.Experiment.plots>`); :data:`PLOTS` draws them by name.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from ..controllers import CONTROLLERS
from ..experiments import ExperimentResult, find_experiment
from ..files import write_atomically
from ..optimal import NAME
from ..optimal import cost_ratios as ratios_of
from .run import Comparison


def subplots(*grid: int, figsize: tuple[float, float], **kwargs: Any) -> tuple[Figure, Any]:
    """A figure and its axes, without pyplot: no global backend or figure registry is touched."""
    fig = Figure(figsize=figsize)
    return fig, fig.subplots(*grid, **kwargs)


def save_figure(fig: Any, path: Path) -> Path:
    """Write ``fig`` to ``path`` as a PNG, atomically."""
    write_atomically(path, lambda stream: fig.savefig(stream, format="png", dpi=120, bbox_inches="tight"))
    return path


def positioning_errors(comparison: Comparison, experiment: str, cost: str, path: Path) -> Path | None:
    """Median positioning error vs step per controller, quartiles shaded (paper Figs. 3, 5, 11, 13)."""
    results = [r for r in comparison.results if (r.experiment, r.cost) == (experiment, cost)]
    if not results:
        return None
    fig, ax = subplots(figsize=(7, 4.5))
    for result in results:
        length = min(len(t.error_norm) for t in result.trajectories)
        errors = np.array([t.error_norm[:length] for t in result.trajectories]) * 1e3
        low, median, high = np.percentile(errors, [25, 50, 75], axis=0)
        steps = np.arange(length)
        (line,) = ax.semilogy(steps, np.maximum(median, 1e-6), label=result.label)
        ax.fill_between(
            steps, np.maximum(low, 1e-6), np.maximum(high, 1e-6), color=line.get_color(), alpha=0.15
        )
    ax.axhline(0.1, color="k", lw=0.8, ls=":", label="0.1 mm")
    ax.set(xlabel="step k", ylabel="||e|| [mm] (median, quartiles)", title=f"{experiment}, {cost} cost")
    ax.set_ylim(1e-4, None)
    ax.legend(fontsize=8)
    ax.grid(True, which="both", alpha=0.3)
    return save_figure(fig, path)


def ellipse_tracking(comparison: Comparison, experiment: str, cost: str, path: Path) -> Path | None:
    """The ellipse in 3-D and the tracking error over time (paper Figs. 7, 8, 15, 16)."""
    results = [r for r in comparison.results if (r.experiment, r.cost) == (experiment, cost)]
    if not results:
        return None
    fig = Figure(figsize=(12, 4.8))
    ax3 = fig.add_subplot(1, 2, 1, projection="3d")
    ax = fig.add_subplot(1, 2, 2)
    desired = results[0].trajectories[0].x_d
    ax3.plot(*desired.T, "k--", lw=1, label="desired")
    for result in results:
        t = result.trajectories[0]
        ax3.plot(*t.x.T, lw=1, label=result.label)
        ax.plot(np.arange(1, len(t.error_norm)), t.error_norm[1:] * 1e3, lw=1, label=result.label)
    ax3.set(xlabel="x [m]", ylabel="y [m]", zlabel="z [m]", title=f"{experiment}, {cost} cost")
    ax3.legend(fontsize=7)
    ax.set(xlabel="instant k", ylabel="tracking error [mm]", title="tracking error")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    return save_figure(fig, path)


def watched_joint(comparison: Comparison, path: Path, experiment: str = "ellipse") -> Path | None:
    """The setup's watched joint (the paper's theta_4) along the experiment's first run, per row (Fig. 19)."""
    watched = comparison.settings.watched_joint
    results = [r for r in comparison.results if r.experiment == experiment]
    if not results or watched is None:
        return None
    fig, ax = subplots(figsize=(7, 4.5))
    for result in results:
        cls = CONTROLLERS.get(result.controller)
        style = "-" if cls is not None and cls.reproduces_paper else ":"
        q = result.trajectories[0].q
        ax.plot(q[:, watched.joint], style, lw=1.2, label=f"{result.label} ({result.cost})")
    for sign in (1, -1):
        ax.axhline(sign * watched.bound, color="r", lw=0.8, ls="--")
    ax.set(
        xlabel="instant k",
        ylabel=f"{watched.label} [rad]",
        title=f"{watched.label} on the {experiment} (bound +-{watched.bound} rad)",
    )
    ax.legend(fontsize=7)
    ax.grid(True, alpha=0.3)
    return save_figure(fig, path)


def step_times(comparison: Comparison, path: Path) -> Path | None:
    """Median time per controller step, per cost (all experiments pooled)."""
    if not comparison.results:
        return None
    costs = list(dict.fromkeys(r.cost for r in comparison.results))
    # Rows without step times (the optimal reference is not a controller) have no bar.
    controllers = list(
        dict.fromkeys(r.controller for r in comparison.results if any(t.step_us.size for t in r.trajectories))
    )
    fig, ax = subplots(figsize=(8, 4.5))
    width = 0.8 / len(costs)
    for i, cost in enumerate(costs):
        medians = []
        for name in controllers:
            times = [
                t.step_us
                for r in comparison.results
                if (r.cost, r.controller) == (cost, name)
                for t in r.trajectories
            ]
            medians.append(float(np.median(np.concatenate(times))) if times else 0.0)
        ax.bar(np.arange(len(controllers)) + i * width, medians, width, label=cost)
    ax.set_xticks(np.arange(len(controllers)) + width * (len(costs) - 1) / 2, controllers, rotation=20)
    ax.set(ylabel="median step time [us]", yscale="log", title="time per controller step (this run)")
    ax.legend()
    ax.grid(True, axis="y", alpha=0.3)
    return save_figure(fig, path)


def _stereo_results(comparison: Comparison, experiment: str, cost: str, field: str) -> list[ExperimentResult]:
    """The results of ``experiment`` x ``cost`` whose trajectories carry ``field`` (stereo records)."""
    return [
        r
        for r in comparison.results
        if (r.experiment, r.cost) == (experiment, cost) and hasattr(r.trajectories[0], field)
    ]


def vision_space(comparison: Comparison, experiment: str, cost: str, path: Path) -> Path | None:
    """The tip's measured centroids in both images, desired path dashed (paper Figs. 24, 29)."""
    results = _stereo_results(comparison, experiment, cost, "pixels")
    if not results:
        return None
    fig, axes = subplots(1, 2, figsize=(12, 4.8))
    desired = results[0].trajectories[0].desired_pixels  # type: ignore[attr-defined]
    for camera, ax in enumerate(axes):
        ax.plot(desired[:, camera, 0], desired[:, camera, 1], "k--", lw=1, label="desired")
        for result in results:
            uv = result.trajectories[0].pixels[:, camera]  # type: ignore[attr-defined]
            ax.plot(uv[:, 0], uv[:, 1], lw=0.8, marker=".", ms=2, label=result.label)
        name = ("left", "right")[camera]
        ax.set(
            xlabel=f"u_{camera + 1} [px]", ylabel=f"v_{camera + 1} [px]", title=f"{name} camera, {cost} cost"
        )
        ax.invert_yaxis()  # image rows grow downward
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    return save_figure(fig, path)


def stereo_errors(comparison: Comparison, experiment: str, cost: str, path: Path) -> Path | None:
    """Tracking error over time against the true tip and as the cameras see it (paper Figs. 21, 25)."""
    results = _stereo_results(comparison, experiment, cost, "measured")
    if not results:
        return None
    fig, axes = subplots(1, 2, figsize=(12, 4.5), sharey=True)
    for result in results:
        t = result.trajectories[0]
        k = np.arange(1, len(t.error_norm))
        axes[0].plot(k, t.error_norm[1:] * 1e3, lw=1, label=result.label)
        axes[1].plot(k, t.camera_error_norm[1:] * 1e3, lw=1, label=result.label)  # type: ignore[attr-defined]
    axes[0].set(xlabel="instant k", ylabel="||x_d - x|| [mm]", title=f"true tip, {cost} cost")
    axes[1].set(xlabel="instant k", title="as the cameras measure it")
    for ax in axes:
        ax.grid(True, alpha=0.3)
    axes[0].legend(fontsize=7)
    return save_figure(fig, path)


def cost_ratios(comparison: Comparison, path: Path) -> Path | None:
    """Per controller, the distribution of cost / optimal cost over the runs (box plots)."""
    pairs = [(r.experiment, r.cost) for r in comparison.results if r.controller == NAME]
    if not pairs:
        return None
    fig, axes = subplots(1, len(pairs), figsize=(4.2 * len(pairs), 4.5), squeeze=False)
    for ax, (experiment, cost) in zip(axes[0], pairs):
        ratios = ratios_of(comparison, experiment, cost)
        names = list(ratios)
        data = [ratios[n][np.isfinite(ratios[n])] for n in names]
        labels = [
            n if np.isfinite(ratios[n]).all() else f"{n}\n({int((~np.isfinite(ratios[n])).sum())} inf)"
            for n in names
        ]
        ax.boxplot([d if d.size else [np.nan] for d in data], showfliers=True)
        ax.set_xticks(np.arange(1, len(names) + 1), labels, rotation=60, fontsize=7)
        ax.axhline(1.0, color="k", lw=0.8, ls=":")
        ax.set(yscale="log", title=f"{experiment}, {cost}", ylabel="cost / optimal cost (per run)")
        ax.grid(True, which="both", axis="y", alpha=0.3)
    fig.tight_layout()
    return save_figure(fig, path)


#: A figure of one experiment row x cost: ``(comparison, experiment, cost, path) -> path or None``.
Plot = Callable[[Comparison, str, str, Path], "Path | None"]

#: The figures an experiment may name, by name, with the suffix of their file names.
PLOTS: dict[str, tuple[Plot, str]] = {
    "positioning-errors": (positioning_errors, ""),
    "ellipse-tracking": (ellipse_tracking, ""),
    "stereo-vision": (vision_space, "_vision"),
    "stereo-errors": (stereo_errors, "_error"),
}


def write_plots(comparison: Comparison, directory: str | Path) -> list[Path]:
    """Every figure the comparison's experiments name, into ``directory``, and the comparison's own."""
    directory = Path(directory)
    written: list[Path | None] = []
    pairs = dict.fromkeys((r.experiment, r.cost, r.task) for r in comparison.results)
    for experiment, cost, task in pairs:
        for name in find_experiment(experiment, task).plots:
            if name in PLOTS:
                plot, suffix = PLOTS[name]
                written.append(
                    plot(comparison, experiment, cost, directory / f"{experiment}{suffix}_{cost}.png")
                )
    watched = comparison.settings.watched_joint
    for experiment, task in dict.fromkeys((r.experiment, r.task) for r in comparison.results):
        if watched is not None and "watched-joint" in find_experiment(experiment, task).plots:
            written.append(
                watched_joint(comparison, directory / f"{watched.label}_{experiment}.png", experiment)
            )
    written.append(step_times(comparison, directory / "step_time.png"))
    written.append(cost_ratios(comparison, directory / "cost_ratio.png"))
    return [p for p in written if p is not None]
