"""The critic file: a checksummed ``.npz`` of plain arrays, validated field by field on load.

:meth:`FuzzyCritic.save <powercube_snac.critic.FuzzyCritic.save>` writes it with
:func:`write_fields`; :meth:`FuzzyCritic.load <powercube_snac.critic.FuzzyCritic.load>`
reads it with :func:`read_fields` (the archive's members and their declared
sizes and array headers before anything is decompressed, then the fields and
format, each field's dtype and shape, the SHA-256 checksum, an optional keyed
signature) and :func:`critic_arguments` (cost, info and task as JSON objects of
bounded length and depth). The contents themselves (finite weights of the
task's shape, a box, K in (0, 1], K W bounded) are then checked by the critic's
constructor.

What the checksum protects: it is a SHA-256 over every field, so it catches a
truncated, bit-flipped or partly rewritten file. It is not a signature: anyone
who edits a file can recompute it. For critics shared between people, save
with a ``key`` (bytes both sides hold) and load with the same ``key``: the file
then carries an HMAC-SHA256 of the checksum, which only a holder of the key
can produce.
"""

from __future__ import annotations

import hashlib
import hmac
import json
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import CriticFileError, InvalidInputError, RobotMismatchError
from .files import write_atomically

FORMAT = "powercube-snac-critic/1"
#: Fields every critic file holds, besides the optional ``robot_name``, ``info`` and
#: ``task`` (files written before pose tasks have none: they are position critics).
REQUIRED_FIELDS = frozenset(
    {"format", "weights", "lower", "upper", "width", "feedback_gain", "cost", "robot_identity"}
)
#: The critic kind a file without a ``kind`` field holds: the zone critic of eq. (12).
ZONE_KIND = "zone"
#: Fields of each kind's file (the zone critic's are :data:`REQUIRED_FIELDS`) and their float fields.
KIND_FIELDS: dict[str, frozenset[str]] = {
    ZONE_KIND: REQUIRED_FIELDS,
    "rpc": frozenset(
        {"format", "kind", "coefficients", "centres", "scale", "lower", "upper", "cost", "robot_identity"}
    ),
}
_KIND_FLOATS: dict[str, tuple[str, ...]] = {
    ZONE_KIND: ("weights", "lower", "upper", "width", "feedback_gain"),
    "rpc": ("coefficients", "centres", "scale", "lower", "upper"),
}
_KIND_SHAPES: dict[str, dict[str, tuple[int, ...]]] = {
    ZONE_KIND: {"lower": (3,), "upper": (3,), "width": (3,), "feedback_gain": ()},
    "rpc": {"lower": (3,), "upper": (3,), "scale": ()},
}
_TEXT_FIELDS = ("format", "kind", "cost", "robot_identity", "robot_name", "info", "task")
_DIGEST_FIELDS = ("checksum", "signature")
#: Gaussian centres per axis a critic may have (training's ``grid`` bound too).
MAX_GRID = 64
#: Largest entry of K W a critic may hold: its costate, eq. (12), times J^T / R is the step.
MAX_COSTATE_GAIN = 1e4
#: The largest weights field: MAX_GRID^3 zones of a 6 x 6 (pose) costate gain, float64.
MAX_WEIGHTS_BYTES = MAX_GRID**3 * 6 * 6 * 8
#: The largest other field (a text field holds at most MAX_TEXT_CHARS characters of 4 bytes).
MAX_TEXT_CHARS = 65_536
_MAX_SMALL_BYTES = 4 * MAX_TEXT_CHARS + 1024
#: Members an archive may hold: the known fields and a few unknown ones (ignored).
MAX_MEMBERS = 32
#: Nesting a cost, info or task JSON object may reach.
MAX_JSON_DEPTH = 16
#: Shortest signing key accepted (bytes).
MIN_KEY_BYTES = 16


def read_fields(
    path: Path, *, require_checksum: bool = True, key: bytes | str | None = None, kind: str | None = ZONE_KIND
) -> dict[str, np.ndarray]:
    """The checked fields of the critic file at ``path``.

    Nothing is decompressed before the archive's members pass :func:`_check_archive`:
    a compressed bomb is refused by its declared sizes, in constant memory.

    Args:
        path: The file.
        require_checksum: Refuse a file without a checksum.
        key: If given, the file must carry a signature made with this key.
        kind: The critic kind the file must hold (:data:`KIND_FIELDS`; a file
            without a ``kind`` field holds a zone critic); ``None``: any kind.

    Raises:
        CriticFileError: Missing, unreadable, too large, foreign, of another
            format or kind, with a field of the wrong dtype or shape, corrupt (checksum
            mismatch), or not signed with ``key``.
        InvalidInputError: A ``key`` shorter than :data:`MIN_KEY_BYTES`.
    """
    secret = None if key is None else as_key(key)
    if not path.is_file():
        raise CriticFileError(str(path), "no such file; train one with `python -m powercube_snac.training`")
    _check_archive(path)
    try:
        with np.load(path, allow_pickle=False) as npz:
            fields = {key: npz[key] for key in npz.files}
    except Exception as exc:  # numpy's header parser alone raises ValueError, SyntaxError, ...
        raise _unreadable(path, exc) from exc
    found = file_kind(path, fields)
    if kind is not None and found != kind:
        raise CriticFileError(
            str(path),
            f"holds a {found!r} critic, not a {kind!r} one; load it with powercube_snac.load_critic(path)",
        )
    missing = KIND_FIELDS[found] - set(fields)
    if missing:
        raise CriticFileError(str(path), f"missing fields {sorted(missing)}; not a powercube-snac critic")
    _check_field_types(path, fields, found)
    if str(fields["format"]) != FORMAT:
        raise CriticFileError(str(path), f"format {str(fields['format'])!r}, expected {FORMAT!r}")
    _check_checksum(path, fields, require_checksum)
    if secret is not None:
        _check_signature(path, fields, secret)
    return fields


def write_fields(
    path: str | Path, payload: Mapping[str, np.ndarray], *, key: bytes | str | None = None
) -> Path:
    """Write a critic's ``payload`` (every field but the format and digests) to ``path``, atomically.

    With a ``key`` the file also carries an HMAC-SHA256 of its checksum.
    """
    secret = None if key is None else as_key(key)
    fields = {"format": np.array(FORMAT), **payload}
    fields["checksum"] = np.array(file_checksum(fields))
    if secret is not None:
        fields["signature"] = np.array(_signature(str(fields["checksum"]), secret))
    return write_atomically(path, lambda stream: np.savez(stream, **fields))  # type: ignore[arg-type]


def identity_fields(critic: Any) -> dict[str, np.ndarray]:
    """The fields naming what a critic is for: its cost, robot, info and task (JSON text, sorted keys)."""
    return {
        "cost": np.array(json.dumps(critic.cost, sort_keys=True)),
        "robot_identity": np.array(critic.robot_identity),
        "robot_name": np.array(critic.robot_name),
        "info": np.array(json.dumps(critic.info, sort_keys=True)),
        "task": np.array(json.dumps(critic.task.params(), sort_keys=True)),
    }


def check_owner(path: Path, critic: Any, robot_identity: str | None, remedy: str) -> None:
    """Refuse a loaded critic that names no robot, or another robot than ``robot_identity``.

    Raises:
        CriticFileError: The critic's robot identity is empty.
        RobotMismatchError: It is not ``robot_identity`` (``remedy`` says how to make one).
    """
    if not critic.robot_identity:
        raise CriticFileError(str(path), "names no robot (its robot identity is empty); remake it: " + remedy)
    if robot_identity is not None and critic.robot_identity != robot_identity:
        raise RobotMismatchError(
            f"critic {path} was made for robot {critic.robot_name!r} (chain {critic.robot_identity}), "
            f"not for this robot (chain {robot_identity}); make one for it with {remedy}"
        )


def as_key(key: object) -> bytes:
    """A signing key as bytes (a ``str`` is UTF-8 encoded).

    Raises:
        InvalidInputError: Not bytes or str, or shorter than :data:`MIN_KEY_BYTES`.
    """
    if isinstance(key, str):
        key = key.encode()
    if not isinstance(key, bytes):
        raise InvalidInputError(f"a signing key is bytes or str, got {type(key).__name__}")
    if len(key) < MIN_KEY_BYTES:
        raise InvalidInputError(
            f"a signing key needs at least {MIN_KEY_BYTES} bytes, got {len(key)}; "
            "use e.g. secrets.token_bytes(32) and share it with whoever loads the critic"
        )
    return key


def file_checksum(fields: Mapping[str, np.ndarray]) -> str:
    """SHA-256 (hex) over every field of a critic file but its digests: name, dtype, shape, bytes."""
    digest = hashlib.sha256()
    for key in sorted(set(fields) - set(_DIGEST_FIELDS)):
        array = np.ascontiguousarray(fields[key])
        digest.update(f"{key}|{array.dtype.str}|{array.shape}|".encode())
        digest.update(array.tobytes())
    return digest.hexdigest()


def file_kind(path: Path, fields: Mapping[str, np.ndarray]) -> str:
    """The critic kind a file's ``fields`` hold (``"zone"`` without a ``kind`` field).

    Raises:
        CriticFileError: A ``kind`` that is not one string of :data:`KIND_FIELDS`.
    """
    if "kind" not in fields:
        return ZONE_KIND
    value = fields["kind"]
    kind = str(value) if value.dtype.kind == "U" and value.shape == () else None
    if kind not in KIND_FIELDS:
        raise CriticFileError(
            str(path), f"holds an unknown critic kind {kind!r} (known: {sorted(KIND_FIELDS)}); not a critic"
        )
    return kind


def _check_field_types(path: Path, fields: Mapping[str, np.ndarray], kind: str = ZONE_KIND) -> None:
    """Every known field has the dtype kind and rank the critic's ``save`` writes."""
    for key in _KIND_FLOATS[kind]:
        if fields[key].dtype != np.float64:
            raise CriticFileError(str(path), f"field {key!r} has dtype {fields[key].dtype}, expected float64")
    for key in (*_TEXT_FIELDS, *_DIGEST_FIELDS):
        if key in fields and (fields[key].dtype.kind != "U" or fields[key].shape != ()):
            raise CriticFileError(
                str(path),
                f"field {key!r} is {fields[key].dtype} of shape {fields[key].shape}, expected one string",
            )
    for key, shape in _KIND_SHAPES[kind].items():
        if fields[key].shape != shape:
            raise CriticFileError(str(path), f"field {key!r} has shape {fields[key].shape}, expected {shape}")


def critic_arguments(path: Path, fields: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """The keyword arguments of ``FuzzyCritic`` held by a file's checked ``fields``.

    Raises:
        CriticFileError: A field that is not what :meth:`FuzzyCritic.save` writes.
    """
    text = check_text_fields(path, fields)
    try:
        return dict(
            weights=fields["weights"],
            lower=fields["lower"],
            upper=fields["upper"],
            width=fields["width"],
            feedback_gain=float(fields["feedback_gain"]),
            robot_identity=str(fields["robot_identity"]),
            robot_name=str(fields.get("robot_name", "")),
            **text,
        )
    except (ValueError, TypeError) as exc:
        raise CriticFileError(str(path), f"invalid contents ({exc}); retrain it") from exc


def check_text_fields(path: Path, fields: Mapping[str, np.ndarray]) -> dict[str, dict[str, Any]]:
    """The cost, info and task of a file's checked ``fields``, as JSON objects of bounded size.

    Raises:
        CriticFileError: A field that is not what a critic's ``save`` writes.
    """
    try:
        cost = _json_object(str(fields["cost"]), "cost")
        info = _json_object(str(fields.get("info", "{}")), "info")
        task = _json_object(str(fields.get("task", '{"name": "position"}')), "task")
        if cost and not (isinstance(cost.get("name"), str) and isinstance(cost.get("params"), dict)):
            raise ValueError('cost must be {"name": str, "params": {...}}')
    except (ValueError, TypeError) as exc:
        raise CriticFileError(str(path), f"invalid contents ({exc}); retrain it") from exc
    return {"cost": cost, "info": info, "task": task}


def _check_archive(path: Path) -> None:
    """Members, declared sizes and array headers of the ``.npz`` at ``path``, read without decompressing data.

    ``zipfile`` never decompresses more than a member's declared size, and an
    array's header (its dtype and shape) must fit in that size, so a file that
    passes is read in memory bounded by :data:`MAX_WEIGHTS_BYTES`.
    """
    try:
        with zipfile.ZipFile(path) as archive:
            members = archive.infolist()
            if len(members) > MAX_MEMBERS:
                raise CriticFileError(
                    str(path), f"{len(members)} members, a critic has at most {MAX_MEMBERS}"
                )
            for member in members:
                _check_member(path, archive, member)
    except CriticFileError:
        raise
    except Exception as exc:  # zipfile and numpy's header parser raise many kinds
        raise _unreadable(path, exc) from exc


def _check_member(path: Path, archive: zipfile.ZipFile, member: zipfile.ZipInfo) -> None:
    weights = member.filename == "weights.npy"
    limit = MAX_WEIGHTS_BYTES + 1024 if weights else _MAX_SMALL_BYTES
    if member.file_size > limit:
        what = f"the weights of {MAX_GRID} centres per axis" if weights else "a critic's other fields"
        raise CriticFileError(
            str(path),
            f"member {member.filename!r} declares {member.file_size} bytes, more than {what} take ({limit}); "
            "not a powercube-snac critic",
        )
    with archive.open(member) as stream:
        shape, dtype = _array_header(stream)
    if dtype.hasobject or int(np.prod(shape, dtype=np.int64)) * dtype.itemsize > member.file_size:
        raise CriticFileError(str(path), f"member {member.filename!r} holds no array of its declared {shape}")


def _unreadable(path: Path, exc: Exception) -> CriticFileError:
    return CriticFileError(str(path), f"not a readable .npz file ({exc}); retrain or re-download it")


def _array_header(stream: Any) -> tuple[tuple[int, ...], np.dtype[Any]]:
    """The shape and dtype an ``.npy`` stream declares (format 1.0 or 2.0, as ``np.savez`` writes)."""
    version = np.lib.format.read_magic(stream)
    if version == (1, 0):
        shape, _, dtype = np.lib.format.read_array_header_1_0(stream)
    elif version == (2, 0):
        shape, _, dtype = np.lib.format.read_array_header_2_0(stream)
    else:
        raise ValueError(f".npy format {version} is not one numpy.savez writes for a critic")
    return shape, dtype


def _json_object(text: str, what: str) -> dict[str, Any]:
    """``text`` parsed as a JSON object of at most :data:`MAX_TEXT_CHARS` and :data:`MAX_JSON_DEPTH`."""
    if len(text) > MAX_TEXT_CHARS:
        raise ValueError(f"{what} holds {len(text)} characters, at most {MAX_TEXT_CHARS}")
    try:
        value = json.loads(text)
    except RecursionError:
        raise ValueError(f"{what} is nested deeper than {MAX_JSON_DEPTH}") from None
    if not isinstance(value, dict):
        raise ValueError(f"{what} must be a JSON object")
    if _depth(value) > MAX_JSON_DEPTH:
        raise ValueError(f"{what} is nested deeper than {MAX_JSON_DEPTH}")
    return value


def _depth(value: object) -> int:
    if isinstance(value, dict):
        return 1 + max(map(_depth, value.values()), default=0)
    if isinstance(value, list):
        return 1 + max(map(_depth, value), default=0)
    return 0


def _signature(checksum: str, key: bytes) -> str:
    return hmac.new(key, checksum.encode(), hashlib.sha256).hexdigest()


def _check_signature(path: Path, fields: Mapping[str, np.ndarray], key: bytes) -> None:
    if "signature" not in fields:
        raise CriticFileError(
            str(path), "is not signed; a key was given, so only a signed critic is accepted"
        )
    if not hmac.compare_digest(str(fields["signature"]), _signature(str(fields["checksum"]), key)):
        raise CriticFileError(
            str(path), "signature mismatch: not signed with this key, or edited after signing; do not use it"
        )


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


def check_weights(values: object, task: str, m: int, feedback_gain: float) -> np.ndarray:
    """The weights of an ``m``-D critic as a float array, refused if unusable (with K)."""
    weights = np.array(values, dtype=float)
    if (
        weights.ndim != 5
        or weights.shape[3:] != (m, m)
        or not 2 <= min(weights.shape[:3]) <= max(weights.shape[:3]) <= MAX_GRID
    ):
        raise InvalidInputError(
            f"weights of a {task} critic must have shape (gx, gy, gz, {m}, {m}) with "
            f"2 <= g <= {MAX_GRID}, got {weights.shape}"
        )
    if not np.isfinite(weights).all():
        raise InvalidInputError("critic weights must be finite")
    if not 0.0 < feedback_gain <= 1.0:
        raise InvalidInputError(f"feedback gain K must be in (0, 1], got {feedback_gain}")
    gain = float(np.abs(weights).max()) * feedback_gain
    if gain > MAX_COSTATE_GAIN:
        raise InvalidInputError(
            f"critic weights K W reach {gain:.3g}: a step of such a critic turns a joint by thousands of "
            f"radians (shipped critics stay below 30, the bound is {MAX_COSTATE_GAIN:g}); retrain it"
        )
    return weights
