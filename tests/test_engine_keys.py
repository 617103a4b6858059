"""Job keys: the canonical JSON of a job's inputs, and what cannot be keyed."""

from __future__ import annotations

import dataclasses
import enum
import hashlib
import math

import numpy as np
import pytest

import powercube_snac as ps
from engine_workload import minimum_norm_block
from powercube_snac.engine import Job, Keyed, canonical, canonical_json, package_digest
from powercube_snac.engine.keys import JOB_FORMAT, function_name
from powercube_snac.experiments.positioning import random_targets


@dataclasses.dataclass(frozen=True)
class Box:
    lower: np.ndarray
    upper: np.ndarray


class Colour(enum.Enum):
    RED = 1


def block(robot: ps.Robot, **inputs: object) -> Job:
    defaults: dict[str, object] = {
        "cost": ps.QuadraticCost(robot.nq),
        "gain": 0.5,
        "runs": 2,
        "steps": 5,
        "seed": 0,
    }
    return Job.of(minimum_norm_block, robot=robot, **{**defaults, **inputs})


def test_plain_values_are_themselves() -> None:
    assert canonical({"a": [1, 2.5, "x", None, True], "b": (3,)}) == {
        "a": [1, 2.5, "x", None, True],
        "b": [3],
    }
    assert canonical(np.float64(0.1)) == 0.1
    assert canonical(np.int32(7)) == 7
    assert canonical(np.bool_(True)) is True


def test_non_finite_floats_are_tagged_not_json_literals() -> None:
    assert canonical([math.nan, math.inf, -math.inf]) == [
        {"$float": "nan"},
        {"$float": "inf"},
        {"$float": "-inf"},
    ]
    # and so differ from the strings
    assert canonical("inf") != canonical(math.inf)


def test_floats_keep_every_bit() -> None:
    a, b = 0.1 + 0.2, 0.3
    assert a != b
    assert canonical_json(canonical(a)) != canonical_json(canonical(b))
    assert float(canonical_json(canonical(a))) == a


def test_arrays_carry_dtype_shape_and_values() -> None:
    value = canonical(np.array([[1.0, 2.0], [3.0, np.inf]]))
    assert value == {
        "$array": {"dtype": "float64", "shape": [2, 2], "values": [1.0, 2.0, 3.0, {"$float": "inf"}]}
    }
    assert canonical(np.zeros(2, dtype=np.float32)) != canonical(np.zeros(2))
    assert canonical(np.zeros((2, 1))) != canonical(np.zeros((1, 2)))


def test_objects_are_asked_what_they_are(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    assert canonical(robot) == {
        "$identity": {"kind": "Robot", "name": robot.name, "identity": robot.identity}
    }
    assert canonical(quadratic) == {
        "$params": {"kind": "QuadraticCost", "name": "quadratic", "params": canonical(quadratic.params())}
    }
    assert canonical(ps.PoseTask(length=0.5)) == {
        "$params": {"kind": "PoseTask", "name": "pose", "params": {"name": "pose", "length": 0.5}}
    }
    assert canonical(Box(np.zeros(1), np.ones(1)))["$dataclass"]["kind"] == "Box"
    assert canonical(Colour.RED) == {"$enum": "Colour.RED"}
    assert canonical(Keyed(object(), "abc")) == {"$keyed": "abc"}


def test_mappings_with_other_keys_are_sorted_items() -> None:
    one = canonical({("b", 1): 2.0, ("a", 2): 1.0})
    two = canonical({("a", 2): 1.0, ("b", 1): 2.0})
    assert one == two == {"$items": [[["a", 2], 1.0], [["b", 1], 2.0]]}


@pytest.mark.parametrize(
    ("value", "path", "message"),
    [
        (object(), "inputs.thing", "cannot be keyed; pass names and numbers"),
        ({"$array": 1}, "inputs.thing", r"keys starting with '\$' are reserved"),
        (np.array(["a"]), "inputs.thing", "only arrays of booleans, integers or floats"),
        ([1, object()], "inputs.thing[1]", "cannot be keyed"),
        (Keyed(1, ""), "inputs.thing", "its key must be a non-empty string"),
    ],
)
def test_what_cannot_be_keyed_is_refused_with_where_it_is(value: object, path: str, message: str) -> None:
    with pytest.raises(ps.exceptions.JobInputError, match=message) as caught:
        Job.of(minimum_norm_block, thing=value)
    assert caught.value.path == path
    assert isinstance(caught.value, ValueError)


def test_a_controller_is_refused_it_does_not_say_what_it_is(robot: ps.Robot) -> None:
    with pytest.raises(ps.exceptions.JobInputError, match=r"inputs.controller \(MinimumNorm\)"):
        Job.of(random_targets, controller=ps.baselines.MinimumNorm(robot), runs=1)


def test_the_key_is_the_sha256_of_the_documented_canonical_json(robot: ps.Robot) -> None:
    job = block(robot)
    text = canonical_json(job.document)
    assert job.key == hashlib.sha256(text.encode("ascii")).hexdigest()
    assert text == canonical_json(
        {
            "format": JOB_FORMAT,
            "format_version": 1,
            "function": "engine_workload:minimum_norm_block",
            "inputs": canonical(dict(job.inputs)),
            "package": {"version": ps.__version__, "source": package_digest()},
        }
    )


def test_the_key_names_the_inputs_not_their_order_or_objects(robot: ps.Robot) -> None:
    job = block(robot)
    assert block(ps.powercube()).key == job.key  # another robot object of the same arm
    reordered = Job.of(minimum_norm_block, **dict(reversed(list(job.inputs.items()))))
    assert reordered.key == job.key
    keys = {
        job.key,
        block(robot, seed=1).key,
        block(robot, gain=0.5000000000000001).key,
        block(robot, cost=ps.QuadraticCost(robot.nq, R_gain=2.0)).key,
        block(ps.robots.example_robot("panda")).key,
        Job.of(random_targets, **job.inputs).key,
    }
    assert len(keys) == 6


def test_the_package_digest_is_a_sha256_of_its_sources() -> None:
    digest = package_digest()
    assert len(digest) == 64 and int(digest, 16) >= 0


def renamed() -> None:
    return None


renamed.__qualname__ = "not_here"


def nested() -> Job:
    def inner() -> None:
        return None

    return Job.of(inner)


@pytest.mark.parametrize(
    ("function", "message"),
    [
        (lambda: None, "a lambda, a nested function"),
        (renamed, "does not import back"),
        ("f", "it is not a function"),
    ],
)
def test_a_job_function_must_import_by_its_name(function: object, message: str) -> None:
    with pytest.raises(ps.InvalidInputError, match=message):
        function_name(function)  # type: ignore[arg-type]


def test_a_nested_function_is_refused() -> None:
    with pytest.raises(ps.InvalidInputError, match="top level of an importable module"):
        nested()


def test_a_job_runs_its_function_on_its_inputs(robot: ps.Robot, quadratic: ps.QuadraticCost) -> None:
    result = block(robot).run()
    direct = minimum_norm_block(robot, quadratic, gain=0.5, runs=2, steps=5, seed=0)
    assert [t.cost for t in result.trajectories] == [t.cost for t in direct.trajectories]
