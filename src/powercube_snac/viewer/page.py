"""One self-contained HTML page: the template, the scene, and MeshCat's viewer script inlined.

MeshCat's Python package ships its browser viewer (three.js, orbit controls and
mesh loaders, MIT licensed) as one script, ``viewer/dist/main.min.js``. It is read
from the installed package at run time and written into the page, so the page
opens from disk with no network and no server.
"""

from __future__ import annotations

import http.server
import importlib.util
import json
import threading
from importlib import resources
from pathlib import Path
from typing import Any

from ..exceptions import ViewerDependencyError

#: The viewer script inside the meshcat package.
LIBRARY_PATH = ("viewer", "dist", "main.min.js")


def library_script() -> str:
    """MeshCat's bundled viewer script, from the installed ``meshcat`` package.

    The package is located, not imported (importing it pulls in ZeroMQ and Tornado).

    Raises:
        ViewerDependencyError: meshcat is not installed.
    """
    spec = importlib.util.find_spec("meshcat")
    locations = [] if spec is None else list(spec.submodule_search_locations or [])
    for location in locations:
        path = Path(location).joinpath(*LIBRARY_PATH)
        if path.is_file():
            return path.read_text(encoding="utf-8")
    raise ViewerDependencyError(
        "meshcat", "the 3-D viewer (it embeds meshcat's viewer script)", 'pip install "powercube-snac[view]"'
    )


def render_page(scene: dict[str, Any]) -> str:
    """The page replaying ``scene`` (see :func:`~powercube_snac.viewer.scene.build_scene`)."""
    template = resources.files(__package__).joinpath("template.html").read_text(encoding="utf-8")
    data = json.dumps(scene, separators=(",", ":"), allow_nan=False).replace("</", "<\\/")
    library = library_script()
    if "</script" in library.lower():
        raise ValueError("the meshcat viewer script contains '</script' and cannot be inlined")
    return (
        template.replace("/*TITLE*/", scene["title"].replace("<", "&lt;"))
        .replace("/*LIBRARY*/", library)
        .replace("/*SCENE*/", data)
    )


def serve(page: str, host: str = "127.0.0.1", port: int = 0) -> http.server.ThreadingHTTPServer:
    """Serve ``page`` at ``http://host:port/`` from a background thread (``port`` 0: any free port).

    Returns:
        The running server; ``server.server_address`` has the port, ``server.shutdown()`` stops it.
    """
    body = page.encode("utf-8")

    class Handler(http.server.BaseHTTPRequestHandler):
        def do_GET(self) -> None:
            if self.path not in ("/", "/index.html"):
                self.send_error(404, "only / is served")
                return
            self.send_response(200)
            self.send_header("Content-Type", "text/html; charset=utf-8")
            self.send_header("Content-Length", str(len(body)))
            self.end_headers()
            self.wfile.write(body)

        def log_message(self, format: str, *args: Any) -> None:
            pass  # the command prints the URL; no log line per request

    server = http.server.ThreadingHTTPServer((host, port), Handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server
