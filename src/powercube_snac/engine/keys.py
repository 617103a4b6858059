"""Jobs and their keys: a job is a top-level function and its inputs; its key, a hash of both.

A :class:`Job` is what the engine runs: ``function(**inputs)``, a pure function of
picklable inputs (each random process in it seeded by an input, never by a shared
generator), so that it gives the same result in this process, on any worker and on
any rerun. Its :attr:`Job.key` names the result in a
:class:`~powercube_snac.engine.store.ResultStore`.

**The key** is the SHA-256 (hex) of the *canonical JSON* of the job's document::

    {"format": "powercube-snac-job", "format_version": 1,
     "function": "module:qualname",
     "inputs": {name: canonical(value), ...},
     "package": {"version": "0.1.0", "source": "<sha256 of the package's code and data>"}}

serialised with sorted keys, no spaces (``separators=(",", ":")``), ASCII only and no
NaN literal. ``canonical`` maps each input value as follows (the value is asked what
it is, never checked against a class of this package):

* ``None``, ``bool``, ``int``, ``str``: themselves; numpy scalars as their Python value;
* a finite ``float``: itself (JSON writes the shortest repr, which reads back exactly);
  NaN and infinities: ``{"$float": "nan" | "inf" | "-inf"}``;
* a numpy array of booleans, integers or floats:
  ``{"$array": {"dtype": "float64", "shape": [...], "values": [flat, canonical]}}``;
* a list or tuple: the list of its items (a tuple and a list of the same items are one
  input); a mapping with ``str`` keys: the object of its items (keys may not start with
  ``$``); any other mapping: ``{"$items": [[key, value], ...]}`` sorted by key;
* an object with a ``str`` attribute ``identity`` (a :class:`~powercube_snac.Robot`: a
  hash of its kinematics): ``{"$identity": {"kind": class name, "name": its name,
  "identity": ...}}``;
* an object with a ``name`` and a ``params()`` method (a cost, a control task):
  ``{"$params": {"kind": class name, "name": ..., "params": canonical(params())}}``;
* a dataclass instance: ``{"$dataclass": {"kind": class name, "fields": {...}}}``;
  an enum member: ``{"$enum": "Class.MEMBER"}``;
* :class:`Keyed` ``(value, key)``: ``{"$keyed": key}``, for a value that is named by how
  it was made (a critic by the key of the job that trained it);
* anything else: :class:`~powercube_snac.JobInputError` (a key must never be guessed).

The ``package`` entry holds the version and a digest of the package's Python files and
data (:func:`package_digest`), so that a changed package never reuses a stored result.
"""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import importlib
import json
import math
from collections.abc import Callable, Mapping
from functools import cached_property, lru_cache
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np

from ..exceptions import InvalidInputError, JobInputError

#: Name and version of the job document (part of every key).
JOB_FORMAT, JOB_FORMAT_VERSION = "powercube-snac-job", 1
#: Packages whose files make :func:`package_digest` (baselines/ ships from its own folder).
SOURCE_PACKAGES = ("powercube_snac", "powercube_snac.baselines")
#: Suffixes of the files :func:`package_digest` reads (code and shipped data, not build products).
SOURCE_SUFFIXES = (".py", ".json", ".npz", ".html")


class Keyed(NamedTuple):
    """An input named by a key of its own instead of its value.

    Attributes:
        value: What the job's function receives.
        key: What the job's key holds for it: e.g. the :attr:`Job.key` of the job that made it.
    """

    value: Any
    key: str


def canonical_json(document: object) -> str:
    """The canonical serialisation of a JSON document: sorted keys, no spaces, ASCII, no NaN."""
    return json.dumps(document, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def canonical(value: object, path: str = "inputs") -> object:
    """The canonical JSON value of a job input (the rules of the module docstring).

    Raises:
        JobInputError: ``value`` (or a part of it, at ``path``) cannot be keyed.
    """
    if value is None or isinstance(value, (bool, int, str)):
        return value
    if isinstance(value, (float, np.floating, np.integer, np.bool_)):
        return _number(value.item() if isinstance(value, np.generic) else value)
    if isinstance(value, Keyed):
        if not isinstance(value.key, str) or not value.key:
            raise JobInputError(path, "Keyed", f"its key must be a non-empty string, got {value.key!r}")
        return {"$keyed": value.key}
    if isinstance(value, np.ndarray):
        return _array(value, path)
    if isinstance(value, (list, tuple)):
        return [canonical(item, f"{path}[{i}]") for i, item in enumerate(value)]
    if isinstance(value, Mapping):
        return _mapping(value, path)
    if isinstance(value, enum.Enum):
        return {"$enum": f"{type(value).__name__}.{value.name}"}
    return _object(value, path)


def _number(value: float | int | bool) -> object:
    if isinstance(value, float) and not math.isfinite(value):
        return {"$float": "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")}
    return value


def _array(value: np.ndarray, path: str) -> object:
    if value.dtype.kind not in "biuf":
        raise JobInputError(
            path, f"array of {value.dtype}", "only arrays of booleans, integers or floats can be keyed"
        )
    values = [_number(item) for item in value.ravel().tolist()]
    return {"$array": {"dtype": value.dtype.name, "shape": list(value.shape), "values": values}}


def _mapping(value: Mapping[Any, Any], path: str) -> object:
    if all(isinstance(k, str) for k in value):
        reserved = [k for k in value if k.startswith("$")]
        if reserved:
            raise JobInputError(path, "mapping", f"keys starting with '$' are reserved, got {reserved}")
        return {k: canonical(v, f"{path}.{k}") for k, v in value.items()}
    items = [[canonical(k, f"{path}<key>"), canonical(v, f"{path}[{k!r}]")] for k, v in value.items()]
    return {"$items": sorted(items, key=lambda item: canonical_json(item[0]))}


def _object(value: object, path: str) -> object:
    kind = type(value).__name__
    identity, name = getattr(value, "identity", None), getattr(value, "name", None)
    if isinstance(identity, str):
        return {"$identity": {"kind": kind, "name": canonical(name, f"{path}.name"), "identity": identity}}
    params = getattr(value, "params", None)
    if callable(params) and isinstance(name, str):
        described = {"kind": kind, "name": name, "params": params()}
        return {"$params": canonical(described, path)}
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        fields = {
            f.name: canonical(getattr(value, f.name), f"{path}.{f.name}") for f in dataclasses.fields(value)
        }
        return {"$dataclass": {"kind": kind, "fields": fields}}
    raise JobInputError(
        path,
        kind,
        "cannot be keyed; pass names and numbers, arrays, dataclasses, an object with an `identity` "
        "(a robot) or with a `name` and `params()` (a cost, a task), or wrap it as Keyed(value, key)",
    )


@lru_cache(maxsize=1)
def package_digest() -> str:
    """SHA-256 (hex) of the package's Python files and shipped data, by relative path.

    Two installations of the same sources give the same digest; any change to the code
    or the data (a critic, the tuned gains) gives another.
    """
    digest = hashlib.sha256()
    for package_name in SOURCE_PACKAGES:
        package = importlib.import_module(package_name)
        for root in map(Path, package.__path__):
            files = sorted(
                p for p in root.rglob("*") if p.suffix in SOURCE_SUFFIXES and "__pycache__" not in p.parts
            )
            for file in files:
                digest.update(f"{package_name}/{file.relative_to(root).as_posix()}\0".encode())
                digest.update(hashlib.sha256(file.read_bytes()).digest())
    return digest.hexdigest()


def package_version() -> str:
    """The installed package's version (``powercube_snac.__version__``)."""
    return str(importlib.import_module("powercube_snac").__version__)


def function_name(function: Callable[..., Any]) -> str:
    """``module:qualname`` of a top-level function, checked to import back as the same object.

    Raises:
        InvalidInputError: A lambda, a nested function, or an object not reachable by its name.
    """
    module, qualname = getattr(function, "__module__", None), getattr(function, "__qualname__", None)
    problem = None
    if not callable(function) or module is None or qualname is None:
        problem = "it is not a function"
    elif "<" in qualname or module == "__main__":
        problem = "a lambda, a nested function or a function of __main__ cannot be imported by a worker"
    else:
        found: Any = importlib.import_module(module)
        for part in qualname.split("."):
            found = getattr(found, part, None)
        if found is not function:
            problem = f"{module}:{qualname} does not import back as this function"
    if problem is not None:
        raise InvalidInputError(
            f"a job's function must be defined at the top level of an importable module ({problem}): "
            f"got {function!r}"
        )
    return f"{module}:{qualname}"


@dataclasses.dataclass(frozen=True, eq=False)
class Job:
    """``function(**inputs)``: one unit of work, named by its :attr:`key`.

    Attributes:
        function: A top-level function of an importable module (workers import it by name).
        inputs: Its keyword arguments, each keyable (module docstring) and picklable.
    """

    function: Callable[..., Any]
    inputs: Mapping[str, Any]

    @classmethod
    def of(cls, function: Callable[..., Any], /, **inputs: Any) -> Job:
        """The job ``function(**inputs)``; its key is computed (and checked) now."""
        job = cls(function, inputs)
        job.key  # noqa: B018 - refuse an unkeyable input here, not in a worker
        return job

    @cached_property
    def document(self) -> dict[str, Any]:
        """The job's document, whose canonical JSON the key hashes (module docstring)."""
        inputs = canonical(dict(self.inputs))
        return {
            "format": JOB_FORMAT,
            "format_version": JOB_FORMAT_VERSION,
            "function": function_name(self.function),
            "inputs": inputs,
            "package": {"version": package_version(), "source": package_digest()},
        }

    @cached_property
    def key(self) -> str:
        """SHA-256 (hex) of the canonical JSON of :attr:`document`."""
        return document_key(self.document)

    def run(self) -> Any:
        """``function(**inputs)``: the job's result."""
        return self.function(**self.inputs)


def document_key(document: Mapping[str, Any]) -> str:
    """The key of a job document: SHA-256 (hex) of its canonical JSON."""
    return hashlib.sha256(canonical_json(document).encode("ascii")).hexdigest()


def run_job(job: Job) -> Any:
    """Run ``job`` (what an executor maps over jobs)."""
    return job.run()


__all__ = ["Job", "Keyed", "canonical", "canonical_json", "document_key", "package_digest", "run_job"]
