"""The rpc critic's "training": one constrained least-squares fit per zone, no eq. (9).

The Riccati start of the linearised step is a matrix function of M = J R^-1 J^T:
its costate is ``w(M) e`` with ``w(mu) = (sqrt(1 + 4 / mu) - 1) / 2``. The fit
makes it exact per state (:mod:`powercube_snac.critic_rpc`): for every zone j
(a centre rho_j of log10 rho) the degree-d Chebyshev polynomial p_j whose
task-space gain ``mu p_j(mu)`` is closest, in relative terms, to the LQR gain
``mu w(mu)`` on a log grid of mu in (0, s], weighted by

* the density of M's eigenvalues over ``samples`` seeded configurations (tip in
  the box, inside the cost's joint bounds; under a cost with bounds every other
  one at R = 1, the weight of a joint far from them) times the mode's cost ``1 + w``,
* plus a bump (``FOCUS``) around rho_j, the modes the zone's errors lie along,

subject to ``GAIN_MIN_SHARE mu <= mu p_j(mu) <= GAIN_MAX`` on the grid: every
mode contracts. Zones with rho_j <= ``BOOST_BELOW`` aim at the boosted gain
``min(BOOST g, max(g, 0.8))``, so the tail of a run converges in fewer steps.
Scale ``s = SCALE_FACTOR`` x the largest sampled eigenvalue. One QP per zone
through ``qpsolvers.solve_ls`` (daqp). The design (issue 22, stage 1) was
chosen on seed 11 and is not a setting.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np
import qpsolvers
from tqdm import tqdm

from ..controllers.snac import SNAC
from ..costs import Cost
from ..critic_rpc import RpcCritic
from ..critics import CRITIC_KINDS
from ..environment import describe_environment
from ..exceptions import InvalidInputError, SolverError, UnknownNameError
from ..robots.robot import Robot
from ..tasks import Task, TrainingSpace

#: Polynomial degree d and the zones' centres in log10 rho.
DEGREE = 8
CENTRES = (-4.0, -3.0, -2.0, -1.0, 0.0)
#: Weight of the bump around a zone's rho (over the eigenvalue density) and its width in decades.
FOCUS = 30.0
WIDTH = 0.35
#: The fitted gain's bounds: GAIN_MIN_SHARE mu <= mu p(mu) <= GAIN_MAX.
GAIN_MAX = 1.9
GAIN_MIN_SHARE = 0.05
#: Zones at rho <= BOOST_BELOW aim at a gain BOOST times the LQR's (at most max(g, 0.8)).
BOOST = 2.0
BOOST_BELOW = 1e-2
BOOST_CAP = 0.8
#: s = SCALE_FACTOR x the largest sampled eigenvalue of M.
SCALE_FACTOR = 1.25
#: Sampled configurations (``ps.train``'s ``targets`` for this critic) and the grid of mu.
SAMPLES = 2000
GRID = 600
SMALLEST_MU = 1e-5
BINS = 60
#: The sample's seed is the run's seed plus this, so it never draws the experiments' seeded starts.
SEED_OFFSET = 10_000


def w_function(mu: np.ndarray) -> np.ndarray:
    """The local LQR costate's eigenvalue function, ``w(mu) = (sqrt(1 + 4 / mu) - 1) / 2``."""
    return 0.5 * (np.sqrt(1.0 + 4.0 / mu) - 1.0)


def chebyshev_basis(mu: np.ndarray, degree: int, scale: float) -> np.ndarray:
    """``T_k(2 mu / s - 1)``, k = 0..d, shape ``(len(mu), d + 1)``."""
    t = 2.0 * mu / scale - 1.0
    out = np.empty((len(mu), degree + 1))
    out[:, 0] = 1.0
    out[:, 1] = t
    for k in range(2, degree + 1):
        out[:, k] = 2.0 * t * out[:, k - 1] - out[:, k - 2]
    return out


def spectrum(
    robot: Robot,
    cost: Cost,
    space: TrainingSpace,
    box: tuple[np.ndarray, np.ndarray],
    samples: int,
    seed: int,
) -> np.ndarray:
    """Eigenvalues of M = J R^-1 J^T over ``samples`` configurations of the fit (module docstring)."""
    lower, upper = cost.joint_bounds(robot)
    Q = robot.sample_configurations(
        samples, *box, seed=seed + SEED_OFFSET, joint_lower=lower, joint_upper=upper
    )
    X, J = np.empty((samples, space.dim)), np.empty((samples, space.dim, robot.nq))
    space.kinematics_into(Q, space.current_goals(Q), X, J)
    R = np.asarray(cost.input_weights(Q, cost.initial_state((samples,))).R, dtype=float)
    R = np.broadcast_to(R, Q.shape).copy()
    if cost.bounded:
        R[1::2] = 1.0
    M = np.einsum("bij,bkj->bik", J / R[:, None, :], J)
    return np.asarray(np.linalg.eigvalsh(M).ravel())


def fit_zone(rho: float, scale: float, eigenvalues: np.ndarray, degree: int = DEGREE) -> np.ndarray:
    """The Chebyshev coefficients ``(d + 1,)`` of the zone centred at ``rho`` (module docstring).

    Raises:
        SolverError: The QP has no solution (it always has one: the bounds admit p = w / 2).
    """
    mu = np.logspace(np.log10(SMALLEST_MU), np.log10(scale), GRID)
    lqr = mu * w_function(mu)
    target = np.minimum(BOOST * lqr, np.maximum(lqr, BOOST_CAP)) if rho <= BOOST_BELOW else lqr
    top = np.log10(scale)
    hist, edges = np.histogram(
        np.log10(np.maximum(eigenvalues, SMALLEST_MU)), bins=BINS, range=(np.log10(SMALLEST_MU), top)
    )
    density = np.interp(np.log10(mu), 0.5 * (edges[1:] + edges[:-1]), hist / max(hist.sum(), 1)) + 1e-4
    base = (1.0 + w_function(mu)) * density
    base /= base.sum()
    bump = np.exp(-((np.log10(mu) - np.log10(rho)) ** 2) / (2.0 * WIDTH**2))
    bump /= bump.sum()
    weights = base + FOCUS * bump * base.max() / bump.max()
    gain = chebyshev_basis(mu, degree, scale) * mu[:, None]
    c = qpsolvers.solve_ls(
        gain / target[:, None],
        np.ones(len(mu)),
        G=np.vstack([gain, -gain]),
        h=np.r_[np.full(len(mu), GAIN_MAX), -GAIN_MIN_SHARE * mu],
        W=np.diag(weights),
        solver="daqp",
    )
    if c is None:
        raise SolverError(
            f"the rpc fit's least-squares problem of the zone at rho = {rho:g} has no solution (daqp); "
            "report it with the robot and cost"
        )
    return np.asarray(c, dtype=float)


def fit_snac(
    robot: Robot,
    cost: Cost,
    space: TrainingSpace,
    box: tuple[np.ndarray, np.ndarray],
    *,
    samples: int | None,
    seed: int,
    progress: bool | None,
    callback: Callable[[int, int], None] | None,
) -> SNAC:
    """The SNAC of the fitted rpc critic for ``cost`` on the space's task (``ps.train(..., critic="rpc")``).

    ``callback(done, total)`` is called after each zone's fit (``total`` zones).

    Raises:
        InvalidInputError: ``samples`` is not a positive integer, or ``seed`` not a non-negative one.
        WorkspaceError: Too few configurations put the tip in the box.
        SolverError: A zone's QP failed.
    """
    samples = _checked_budget(samples, seed)
    started = time.perf_counter()
    eigenvalues = spectrum(robot, cost, space, box, int(samples), int(seed))
    scale = SCALE_FACTOR * float(eigenvalues.max())
    show = sys.stderr.isatty() if progress is None else progress
    rows = []
    for centre in tqdm(CENTRES, unit="zone", disable=not show, desc=f"fitting {cost.name}"):
        rows.append(fit_zone(10.0**centre, scale, eigenvalues))
        if callback is not None:
            callback(len(rows), len(CENTRES))
    report: dict[str, Any] = {
        "critic": "rpc",
        "samples": int(samples),
        "seed": int(seed),
        "degree": DEGREE,
        "focus": FOCUS,
        "boost": BOOST,
        "gain_bounds": [GAIN_MIN_SHARE, GAIN_MAX],
        "scale_factor": SCALE_FACTOR,
        "largest_eigenvalue": float(eigenvalues.max()),
        "seconds": time.perf_counter() - started,
    }
    critic = RpcCritic(
        np.array(rows),
        CENTRES,
        scale,
        task=space.task,
        lower=box[0],
        upper=box[1],
        cost={"name": cost.name, "params": cost.params()},
        robot_identity=robot.identity,
        robot_name=robot.name,
        info={"training": report, "box": {"lower": box[0].tolist(), "upper": box[1].tolist()}},
    )
    critic.info["environment"] = describe_environment()
    return SNAC(robot, critic, cost)


#: ``fit(robot, cost, space, box, *, samples, seed, progress, callback) -> SNAC`` of a fitted critic kind.
Fit = Callable[..., SNAC]
#: The critic kinds made by a fit instead of eq. (9) training, by kind.
FITS: dict[str, Fit] = {"rpc": fit_snac}


def fit_of(
    task: Task, critic: object, zone_options: Mapping[str, Any], samples: object, seed: object
) -> Fit | None:
    """The fit of a fitted critic kind (:data:`FITS`), ``None`` for the zone critic trained here.

    Raises:
        UnknownNameError: ``critic`` is not a critic kind.
        InvalidInputError: A zone-training option given for a fitted kind, or a bad budget or seed.
    """
    kind = task.default_critic if critic is None else critic
    if not isinstance(kind, str) or kind not in CRITIC_KINDS:
        raise UnknownNameError("critic kind", str(kind), CRITIC_KINDS)
    fit = FITS.get(kind)
    given = sorted(name for name, value in zone_options.items() if value is not None)
    if fit is not None and given:
        raise InvalidInputError(
            f"{', '.join(given)} apply to critic='zone' (the eq. (9) training), not to the fitted "
            f"critic={kind!r}, which takes cube, targets (sampled configurations), seed, progress "
            "and callback; leave them out, or pass critic='zone'"
        )
    if fit is not None:
        _checked_budget(samples, seed)
    return fit


def _checked_budget(samples: object, seed: object) -> int:
    """The sample size (:data:`SAMPLES` for ``None``), checked with the seed.

    Raises:
        InvalidInputError: ``samples`` not a positive integer, or ``seed`` not a non-negative one.
    """
    samples = SAMPLES if samples is None else samples
    for name, value, least in (("targets (sampled configurations)", samples, 1), ("seed", seed, 0)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < least:
            raise InvalidInputError(f"{name} of the rpc fit must be an integer >= {least}, got {value!r}")
    return int(samples)  # type: ignore[call-overload]
