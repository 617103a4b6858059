"""The tests' headless browser: Debian's Chromium through the playwright wheel (viewer and docs)."""

from __future__ import annotations

import os

import pytest

from powercube_snac.viewer.browser import chromium_path


def browser_or_skip() -> None:
    """Skip without Chromium or Playwright, except in CI (.ci/run installs both): there it fails."""
    try:
        import playwright  # noqa: F401
    except ImportError:
        missing = "playwright"
    else:
        missing = "" if chromium_path() else "chromium"
    if missing:
        if os.environ.get("CI"):
            pytest.fail(f"{missing} is missing in CI; .ci/run installs it")
        pytest.skip(f"{missing} is not installed")
