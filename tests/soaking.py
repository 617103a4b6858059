"""What the soak (``tests/test_soak.py``) found, per robot, cost and controller.

With ``PCSNAC_SOAK_REPORT=FILE`` the session writes :func:`report` there as
JSON (``conftest.pytest_sessionfinish``): the README's soak figures.
"""

from __future__ import annotations

from collections import Counter
from typing import Any

#: "robot/cost/controller" -> {"episodes", "steps", "non_finite", "violations", "over_step_limit",
#: "max_step_rad", "statuses"}; "violations" is None for a controller that is not limit-aware.
SOAKED: dict[str, dict[str, Any]] = {}


def report() -> dict[str, Any]:
    """The runs, and their totals per controller (over both robots and costs)."""
    totals: dict[str, dict[str, Any]] = {}
    for key, run in sorted(SOAKED.items()):
        name = key.rsplit("/", 1)[1]
        total = totals.setdefault(
            name,
            {
                "episodes": 0,
                "steps": 0,
                "non_finite": 0,
                "violations": 0,
                "limit_aware_episodes": 0,
                "over_step_limit": 0,
                "max_step_rad": 0.0,
                "statuses": Counter(),
            },
        )
        for field in ("episodes", "steps", "non_finite", "over_step_limit"):
            total[field] += run[field]
        if run["violations"] is not None:
            total["violations"] += run["violations"]
            total["limit_aware_episodes"] += run["episodes"]
        total["max_step_rad"] = max(total["max_step_rad"], run["max_step_rad"])
        total["statuses"].update(run["statuses"])
    for total in totals.values():
        total["statuses"] = dict(sorted(total["statuses"].items()))
    return {"per_controller": totals, "runs": dict(sorted(SOAKED.items()))}
