"""Validation of user input at the public boundary: vectors and boxes."""

from __future__ import annotations

import math

import numpy as np

from .exceptions import InvalidInputError

_FLOAT64 = np.dtype(np.float64)
#: Largest distance from the origin a box of tip positions may reach [m] (no arm reaches a kilometre).
MAX_BOX = 1e3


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
        vector = as_real_array(value, f"{name} must be a vector of {size} numbers", name)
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


def as_real_array(value: object, what: str, name: str) -> np.ndarray:
    """``value`` as a float array, refusing what a cast would change or invent.

    Complex numbers (a cast drops the imaginary parts), strings and bytes (numpy
    reads ``"1.5"`` as 1.5), ragged nestings and objects that are not numbers are
    refused.

    Raises:
        InvalidInputError: ``what`` (a sentence saying what is expected), with the reason.
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError) as exc:  # a ragged nesting
        raise InvalidInputError(what) from exc
    if raw.dtype.kind in "USV" or (raw.dtype.kind == "O" and _has_text(raw)):
        raise InvalidInputError(f"{what}, not text: {name} held strings or bytes")
    if np.iscomplexobj(raw) or (raw.dtype.kind == "O" and any(isinstance(v, complex) for v in raw.flat)):
        raise InvalidInputError(f"{name} must be real, got complex numbers")
    try:
        return np.asarray(raw, dtype=float)
    except (TypeError, ValueError, OverflowError) as exc:
        raise InvalidInputError(what) from exc


def _has_text(raw: np.ndarray) -> bool:
    return any(isinstance(v, (str, bytes, bytearray)) for v in raw.flat)


def is_real_number(value: object) -> bool:
    """Whether ``value`` is one real number (not a bool, a string or an array)."""
    return isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)


def as_count(value: object, name: str) -> int:
    """``value`` as a count: a whole number >= 1 (an int, or a float such as 2.0), not a bool.

    Raises:
        InvalidInputError: Anything else (a string, None, 1.5, 0, inf).
    """
    if isinstance(value, (int, np.integer)) and not isinstance(value, bool) and value >= 1:
        return int(value)
    whole = isinstance(value, (float, np.floating)) and math.isfinite(value) and float(value).is_integer()
    if whole and float(value) >= 1:  # type: ignore[arg-type]
        return int(float(value))  # type: ignore[arg-type]
    raise InvalidInputError(f"{name} must be a positive integer, got {value!r}")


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
    if max(float(np.abs(lo).max()), float(np.abs(hi).max())) > MAX_BOX:
        raise InvalidInputError(
            f"{name} reaches {max(np.abs(lo).max(), np.abs(hi).max()):.3g} m from the origin; a box of tip "
            f"positions lies within {MAX_BOX:g} m (give it in metres)"
        )
    return lo, hi


def as_joint_range(
    lower: object | None, upper: object | None, limits: tuple[np.ndarray, np.ndarray]
) -> tuple[np.ndarray, np.ndarray]:
    """Bounds to draw joints in [rad]: ``lower`` and ``upper``, the joint ``limits`` where ``None``.

    Raises:
        InvalidInputError: Not finite vectors of the limits' size, or ``lower > upper`` for a joint.
    """
    nq = len(limits[0])
    q_lo = limits[0] if lower is None else as_vector(lower, nq, "joint_lower")
    q_hi = limits[1] if upper is None else as_vector(upper, nq, "joint_upper")
    if np.any(q_lo > q_hi):
        raise InvalidInputError(
            f"joint_lower must not exceed joint_upper, got {q_lo.tolist()} > {q_hi.tolist()} [rad]"
        )
    return q_lo, q_hi
