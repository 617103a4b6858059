"""Validation of user input at the public boundary: vectors and boxes."""

from __future__ import annotations

import math

import numpy as np

from .exceptions import InvalidInputError

_FLOAT64 = np.dtype(np.float64)


def as_vector(value: object, size: int, name: str, *, finite_norm: bool = False) -> np.ndarray:
    """Return ``value`` as a finite float vector of length ``size``.

    Args:
        value: Anything array-like.
        size: The length it must have.
        name: Its name in the message.
        finite_norm: Also refuse a vector whose squared norm overflows (an
            entry beyond about 1e154), as the kernels' fast check does.

    Raises:
        InvalidInputError: Wrong shape, a NaN or infinite entry, or too large.
    """
    if type(value) is np.ndarray and value.dtype is _FLOAT64:  # the hot path: nothing to convert
        vector = value
    else:
        try:
            complex_input = np.iscomplexobj(value)  # type: ignore[arg-type]
            if not complex_input:  # a cast to float would drop the imaginary parts
                vector = np.asarray(value, dtype=float)
        except (TypeError, ValueError, OverflowError) as exc:
            raise InvalidInputError(f"{name} must be a vector of {size} numbers") from exc
        if complex_input:
            raise InvalidInputError(f"{name} must be real, got complex numbers")
    if vector.shape != (size,):
        raise InvalidInputError(f"{name} must have shape ({size},), got {vector.shape}")
    # One dot product is the cheapest check of a short vector: NaN and inf make it
    # NaN or inf. It also overflows (with a RuntimeWarning) for entries beyond
    # ~1e154, which the exact check then lets through unless ``finite_norm``.
    if not math.isfinite(float(vector @ vector)):
        if not np.isfinite(vector).all():
            raise InvalidInputError(f"{name} must be finite, got {vector.tolist()}")
        if finite_norm:
            raise InvalidInputError(
                f"{name} is too large (largest entry {np.abs(vector).max():.3e}: its squared norm "
                "overflows); pass a value in the robot's units (metres, radians)"
            )
    return vector


def is_real_number(value: object) -> bool:
    """Whether ``value`` is one real number (not a bool, a string or an array)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def as_seed(seed: object, name: str = "seed") -> int | np.random.Generator:
    """Return ``seed`` if numpy can seed a generator with it: an integer >= 0, or a Generator.

    Raises:
        InvalidInputError: Anything else (negative, fractional, not a number).
    """
    if isinstance(seed, np.random.Generator):
        return seed
    if isinstance(seed, (int, np.integer)) and not isinstance(seed, bool) and seed >= 0:
        return int(seed)
    raise InvalidInputError(f"{name} must be an integer >= 0 (or a numpy Generator), got {seed!r}")


def as_box(lower: object, upper: object, name: str = "box") -> tuple[np.ndarray, np.ndarray]:
    """Return an axis-aligned box of tip positions as two 3-vectors [m].

    Raises:
        InvalidInputError: Wrong shape, non-finite, or not lower < upper.
    """
    lo, hi = as_vector(lower, 3, f"{name} lower corner"), as_vector(upper, 3, f"{name} upper corner")
    if not np.all(lo < hi):
        raise InvalidInputError(f"{name} needs lower < upper on every axis, got {lo} and {hi}")
    return lo, hi
