"""Validation of user input at the public boundary: vectors and boxes."""

from __future__ import annotations

import math

import numpy as np

from .exceptions import InvalidInputError


def as_vector(value: object, size: int, name: str) -> np.ndarray:
    """Return ``value`` as a finite float vector of length ``size``.

    Raises:
        InvalidInputError: Wrong shape, or a NaN or infinite entry.
    """
    try:
        vector = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidInputError(f"{name} must be a vector of {size} numbers") from exc
    if vector.shape != (size,):
        raise InvalidInputError(f"{name} must have shape ({size},), got {vector.shape}")
    # One dot product is the cheapest finiteness check of a short vector.
    if not math.isfinite(float(vector @ vector)):
        raise InvalidInputError(f"{name} must be finite, got {vector.tolist()}")
    return vector


def as_box(lower: object, upper: object, name: str = "box") -> tuple[np.ndarray, np.ndarray]:
    """Return an axis-aligned box of tip positions as two 3-vectors [m].

    Raises:
        InvalidInputError: Wrong shape, non-finite, or not lower < upper.
    """
    lo, hi = as_vector(lower, 3, f"{name} lower corner"), as_vector(upper, 3, f"{name} upper corner")
    if not np.all(lo < hi):
        raise InvalidInputError(f"{name} needs lower < upper on every axis, got {lo} and {hi}")
    return lo, hi
