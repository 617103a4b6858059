"""What the soak (``tests/test_soak.py``) found, per robot, cost and controller.

With ``PCSNAC_SOAK_REPORT=FILE`` the session writes :data:`SOAKED` there as
JSON (``conftest.pytest_sessionfinish``): the README's soak figures.
"""

from __future__ import annotations

#: "robot/cost/controller" -> {"episodes", "steps", "non_finite", "violations", "max_step_rad", "statuses"}.
SOAKED: dict[str, dict[str, object]] = {}
