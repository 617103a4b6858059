"""The critic file: a checksummed ``.npz`` of plain arrays, validated field by field on load.

:meth:`FuzzyCritic.save <powercube_snac.critic.FuzzyCritic.save>` writes it with
:func:`write_fields`; :meth:`FuzzyCritic.load <powercube_snac.critic.FuzzyCritic.load>`
reads it with :func:`read_fields` (a readable ``.npz`` with the fields and
format, each field's dtype and shape, the SHA-256 checksum) and
:func:`critic_arguments` (cost, info and task as JSON objects). The contents
themselves (finite weights of the task's shape, a box, K in (0, 1]) are then
checked by the critic's constructor.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import CriticFileError
from .files import write_atomically

FORMAT = "powercube-snac-critic/1"
#: Fields every critic file holds, besides the optional ``robot_name``, ``info`` and
#: ``task`` (files written before pose tasks have none: they are position critics).
REQUIRED_FIELDS = frozenset(
    {"format", "weights", "lower", "upper", "width", "feedback_gain", "cost", "robot_identity"}
)
_FLOAT_FIELDS = ("weights", "lower", "upper", "width", "feedback_gain")
_TEXT_FIELDS = ("format", "cost", "robot_identity", "robot_name", "info", "task")


def read_fields(path: Path, *, require_checksum: bool = True) -> dict[str, np.ndarray]:
    """The checked fields of the critic file at ``path``.

    Raises:
        CriticFileError: Missing, unreadable, foreign, of another format, with a
            field of the wrong dtype or shape, or corrupt (checksum mismatch).
    """
    if not path.is_file():
        raise CriticFileError(str(path), "no such file; train one with `python -m powercube_snac.training`")
    try:
        with np.load(path, allow_pickle=False) as npz:
            fields = {key: npz[key] for key in npz.files}
    except Exception as exc:  # numpy's header parser alone raises ValueError, SyntaxError, ...
        raise CriticFileError(
            str(path), f"not a readable .npz file ({exc}); retrain or re-download it"
        ) from exc
    missing = REQUIRED_FIELDS - set(fields)
    if missing:
        raise CriticFileError(str(path), f"missing fields {sorted(missing)}; not a powercube-snac critic")
    _check_field_types(path, fields)
    if str(fields["format"]) != FORMAT:
        raise CriticFileError(str(path), f"format {str(fields['format'])!r}, expected {FORMAT!r}")
    _check_checksum(path, fields, require_checksum)
    return fields


def write_fields(path: str | Path, payload: Mapping[str, np.ndarray]) -> Path:
    """Write a critic's ``payload`` (every field but the format and checksum) to ``path``, atomically."""
    fields = {"format": np.array(FORMAT), **payload}
    fields["checksum"] = np.array(file_checksum(fields))
    return write_atomically(path, lambda stream: np.savez(stream, **fields))  # type: ignore[arg-type]


def file_checksum(fields: Mapping[str, np.ndarray]) -> str:
    """SHA-256 (hex) over every field of a critic file but ``checksum``: name, dtype, shape, bytes."""
    digest = hashlib.sha256()
    for key in sorted(set(fields) - {"checksum"}):
        array = np.ascontiguousarray(fields[key])
        digest.update(f"{key}|{array.dtype.str}|{array.shape}|".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


def _check_field_types(path: Path, fields: Mapping[str, np.ndarray]) -> None:
    """Every known field has the dtype kind and rank :meth:`FuzzyCritic.save` writes."""
    for key in _FLOAT_FIELDS:
        if fields[key].dtype != np.float64:
            raise CriticFileError(str(path), f"field {key!r} has dtype {fields[key].dtype}, expected float64")
    for key in (*_TEXT_FIELDS, "checksum"):
        if key in fields and (fields[key].dtype.kind != "U" or fields[key].shape != ()):
            raise CriticFileError(
                str(path),
                f"field {key!r} is {fields[key].dtype} of shape {fields[key].shape}, expected one string",
            )
    shapes = {"lower": (3,), "upper": (3,), "width": (3,), "feedback_gain": ()}
    for key, shape in shapes.items():
        if fields[key].shape != shape:
            raise CriticFileError(str(path), f"field {key!r} has shape {fields[key].shape}, expected {shape}")


def critic_arguments(path: Path, fields: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """The keyword arguments of ``FuzzyCritic`` held by a file's checked ``fields``.

    Raises:
        CriticFileError: A field that is not what :meth:`FuzzyCritic.save` writes.
    """
    try:
        cost = json.loads(str(fields["cost"]))
        info = json.loads(str(fields.get("info", "{}")))
        task = json.loads(str(fields.get("task", '{"name": "position"}')))
        if not isinstance(cost, dict) or not isinstance(info, dict) or not isinstance(task, dict):
            raise ValueError("cost, info and task must be JSON objects")
        if cost and not (isinstance(cost.get("name"), str) and isinstance(cost.get("params"), dict)):
            raise ValueError('cost must be {"name": str, "params": {...}}')
        return dict(
            weights=fields["weights"],
            lower=fields["lower"],
            upper=fields["upper"],
            width=fields["width"],
            feedback_gain=float(fields["feedback_gain"]),
            cost=cost,
            robot_identity=str(fields["robot_identity"]),
            robot_name=str(fields.get("robot_name", "")),
            info=info,
            task=task,
        )
    except (ValueError, TypeError) as exc:
        raise CriticFileError(str(path), f"invalid contents ({exc}); retrain it") from exc


def _check_checksum(path: Path, fields: Mapping[str, np.ndarray], required: bool) -> None:
    if "checksum" not in fields:
        if required:
            raise CriticFileError(
                str(path),
                "has no checksum (written before checksums were added); if you trust it, load it once "
                "with FuzzyCritic.load(path, require_checksum=False) and save it again",
            )
        return
    if str(fields["checksum"]) != file_checksum(fields):
        raise CriticFileError(
            str(path), "checksum mismatch: the file is corrupt or was edited; retrain or re-download it"
        )
