"""One self-contained HTML page: the template, the scene, and MeshCat's viewer script inlined.

MeshCat's Python package ships its browser viewer (three.js, orbit controls and
mesh loaders, MIT licensed) as one script, ``viewer/dist/main.min.js``. It is read
from the installed package at run time and written into the page, so the page
opens from disk with no network and no server.
"""

from __future__ import annotations

import http.server
import importlib.util
import ipaddress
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


def _ip(name: str) -> ipaddress.IPv4Address | ipaddress.IPv6Address | None:
    try:
        return ipaddress.ip_address(name.strip("[]"))
    except ValueError:
        return None


def host_is_own(header: str | None, host: str, port: int) -> bool:
    """Whether a request's ``Host`` header names the server's own address.

    Accepted: the address served on (an IP literal, or ``localhost`` when served
    on a loopback address; any IP literal when served on all interfaces), with
    the server's port. A name that only resolves to the address (what a DNS
    rebinding page sends) is not its own address.
    """
    if not header:
        return False
    name, _, given_port = header.strip().rpartition(":")
    if not name or given_port != str(port) or (name.count(":") and not name.startswith("[")):
        return False
    served, asked = _ip(host), _ip(name)
    if host.lower() == "localhost" or (served is not None and served.is_loopback):
        return name.lower() == "localhost" or (asked is not None and asked.is_loopback)
    if served is not None and served.is_unspecified:
        return asked is not None
    return name.lower() == host.lower() or (asked is not None and asked == served)


def serve(page: str, host: str = "127.0.0.1", port: int = 0) -> http.server.ThreadingHTTPServer:
    """Serve ``page`` at ``http://host:port/`` from a background thread (``port`` 0: any free port).

    Only ``GET /`` whose ``Host`` header is the server's own address is answered
    (:func:`host_is_own`); others get 421 (a DNS rebinding page cannot read it).

    Returns:
        The running server; ``server.server_address`` has the port, ``server.shutdown()`` stops it.
    """
    body = page.encode("utf-8")

    class Handler(http.server.BaseHTTPRequestHandler):
        port = 0  # the bound port, set once the server is up

        def do_GET(self) -> None:
            if not host_is_own(self.headers.get("Host"), host, self.port):
                self.send_error(421, "the Host header is not this server's address")
                return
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
    Handler.port = int(server.server_address[1])
    threading.Thread(target=server.serve_forever, daemon=True).start()
    return server
