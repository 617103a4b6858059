"""Open a written viewer page in headless Chromium: the tests' browser and the docs' screenshot.

``python -m powercube_snac screenshot PAGE.html OUT.png --step K`` saves what
the page shows at step K. It drives Debian's ``chromium`` through Playwright's
Python package (``pip install playwright``; no ``playwright install``: the
system browser is used), with a fresh profile and no network services.
"""

from __future__ import annotations

import shutil
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..exceptions import ViewerDependencyError

#: Chromium switches: headless as root, software WebGL, nothing fetched in the background.
CHROMIUM_ARGS = (
    "--no-sandbox",
    "--disable-gpu",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
)


#: True once a viewer page has drawn its scene.
VIEWER_READY = "window.powercubeView && window.powercubeView.ready"


def chromium_path() -> str | None:
    """The system Chromium (Debian's ``chromium`` package), if installed."""
    return shutil.which("chromium") or shutil.which("chromium-browser")


@dataclass
class OpenedPage:
    """A viewer page open in Chromium, with everything it asked the network for.

    Attributes:
        page: The Playwright page.
        requests: URLs of every request the page made (the page's own ``file://`` URL included).
        errors: Uncaught JavaScript errors.
    """

    page: Any
    requests: list[str] = field(default_factory=list)
    errors: list[str] = field(default_factory=list)

    def show_step(self, step: int) -> None:
        """Move the timeline to ``step`` as a user does (set the range input, fire ``input``)."""
        self.page.evaluate(
            "k => { const s = document.getElementById('step'); s.value = String(k);"
            " s.dispatchEvent(new Event('input')); }",
            step,
        )

    def canvas_png(self) -> bytes:
        """A PNG of the 3-D canvas alone."""
        png: bytes = self.page.locator("#scene canvas").screenshot()
        return png


@contextmanager
def open_page(
    html: Path,
    *,
    width: int = 1200,
    height: int = 750,
    timeout_s: float = 60.0,
    ready: str = VIEWER_READY,
) -> Iterator[OpenedPage]:
    """Open ``html`` in headless Chromium and wait until ``ready`` holds (a viewer page: its scene is drawn).

    Args:
        html: The page.
        width: Viewport width [px].
        height: Viewport height [px].
        timeout_s: How long to wait for ``ready`` [s].
        ready: A JavaScript expression that is true once the page is ready (another page than
            the viewer's: ``"document.readyState === 'complete'"``).

    Raises:
        ViewerDependencyError: Playwright or Chromium is not installed.
    """
    try:
        from playwright.sync_api import sync_playwright
    except ImportError as exc:
        raise ViewerDependencyError(
            "playwright", "driving Chromium", "pip install playwright  # no `playwright install`"
        ) from exc
    executable = chromium_path()
    if executable is None:
        raise ViewerDependencyError("chromium", "opening the page", "apt-get install chromium")
    with tempfile.TemporaryDirectory(prefix="powercube-view-") as profile, sync_playwright() as playwright:
        context = playwright.chromium.launch_persistent_context(
            profile,
            executable_path=executable,
            headless=True,
            args=list(CHROMIUM_ARGS),
            viewport={"width": width, "height": height},
        )
        try:
            page = context.new_page()
            opened = OpenedPage(page)
            page.on("request", lambda request: opened.requests.append(request.url))
            page.on("pageerror", lambda error: opened.errors.append(str(error)))
            page.goto(Path(html).resolve().as_uri())
            page.wait_for_function(ready, timeout=timeout_s * 1e3)
            yield opened
        finally:
            context.close()
