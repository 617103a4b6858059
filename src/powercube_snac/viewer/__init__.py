"""The 3-D browser viewer: the arm's shapes, the replayed scene, the self-contained page."""

from .geometry import ArmGeometry, arm_geometry
from .page import library_script, render_page, serve
from .scene import build_scene

__all__ = ["ArmGeometry", "arm_geometry", "build_scene", "library_script", "render_page", "serve"]
