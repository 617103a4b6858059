"""Simulated eye-to-hand stereo vision of the tool tip (Section VII)."""

from __future__ import annotations

from .camera import PinholeCamera
from .stereo import StereoMeasurement, StereoRig, default_rig
from .triangulation import triangulate

__all__ = ["PinholeCamera", "StereoMeasurement", "StereoRig", "default_rig", "triangulate"]
