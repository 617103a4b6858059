"""Fuzzing ``train`` with bad budgets, boxes and settings: each is refused at once, by the package's error.

Every example holds at least one bad argument (so none starts a real training
run); the rest are drawn from good and bad values alike.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

import powercube_snac as ps
from fuzzing import call, fuzz

_NOT_A_NUMBER = st.sampled_from(["10", [1], object(), 1j])  # not None: the default of K, cube, ...
BAD = {
    # (None is no bad budget: it is the critic kind's default, 500 000 targets of the zone critic.)
    "targets": st.integers(max_value=0) | st.floats(allow_nan=True) | _NOT_A_NUMBER,
    "seed": st.integers(max_value=-1) | st.floats(allow_nan=True) | _NOT_A_NUMBER | st.just(True),
    "grid": st.integers(max_value=1) | st.integers(min_value=65) | st.floats(allow_nan=True) | _NOT_A_NUMBER,
    "K": st.floats(allow_nan=True).filter(lambda k: not 0.0 < k <= 1.0) | _NOT_A_NUMBER,
    "batch": st.integers(max_value=0) | _NOT_A_NUMBER,
    "n_max": st.integers(max_value=0) | st.floats(),
    "learning_rate": st.floats(max_value=0.0) | st.just(math.nan) | _NOT_A_NUMBER,
    "epsilon_e": st.floats(max_value=0.0) | st.just(math.nan) | _NOT_A_NUMBER,
    "cost": st.text(max_size=8).filter(lambda s: s not in ("quadratic", "joint-limit")) | _NOT_A_NUMBER,
    "cube": st.one_of(
        st.tuples(st.lists(st.floats(allow_nan=True), max_size=4), st.lists(st.floats(), max_size=4)).filter(
            lambda box: not (len(box[0]) == len(box[1]) == 3)  # a 3-D box of floats may be a good one
        ),
        st.tuples(st.just([0.7, 0.25, 0.3]), st.just([0.2, -0.25, 0.0])),  # upper < lower
        st.tuples(st.just([0.2, -0.25, math.nan]), st.just([0.7, 0.25, 0.3])),
        st.tuples(st.just([2.0, 2.0, 2.0]), st.just([2.1, 2.1, 2.1])),  # out of reach (a 2 s check)
        st.tuples(st.just([0.2, -0.25]), st.just([0.7, 0.25, 0.3])),
        _NOT_A_NUMBER,
    ),
    "unknown_setting": st.integers(),
}
GOOD = {"targets": st.integers(1, 50), "seed": st.integers(0, 9), "grid": st.integers(2, 6)}


@st.composite
def bad_arguments(draw: st.DrawFn) -> dict[str, object]:
    bad = draw(st.sampled_from(sorted(BAD)))
    value = draw(BAD[bad])
    kwargs = {name: draw(strategy) for name, strategy in GOOD.items() if name != bad and draw(st.booleans())}
    return {**kwargs, bad: value}


class StartedTraining(Exception):
    """Raised by the callback: the arguments were accepted and training began (a test failure)."""


def _started(done: int, total: int) -> None:
    raise StartedTraining(f"training started ({done}/{total}): the arguments were accepted")


@fuzz(1000)
@given(kwargs=bad_arguments())
def test_train_refuses_bad_arguments(robot: ps.Robot, kwargs: dict[str, object]) -> None:
    cost = kwargs.pop("cost", "quadratic")
    snac, error = call(
        "train",
        lambda: ps.train(robot, cost, progress=False, callback=_started, **kwargs),  # type: ignore[arg-type]
    )
    assert snac is None and isinstance(error, ps.PowercubeSnacError), (kwargs, cost)
    assert str(error)


def test_the_bad_values_are_refused_one_by_one(robot: ps.Robot) -> None:
    """Each kind of bad value, alone, with its message (the fuzz above mixes them)."""
    cases = {
        "seed": (-1, "seed must be an integer >= 0"),
        "grid": ("5", "grid must be an integer in [2, 64]"),
        "K": (0.0, "feedback gain K must be a number in (0, 1]"),
        "learning_rate": ("fast", "learning_rate must be a number"),
        "bogus": (1, "the settings train() takes are"),
    }
    for name, (value, message) in cases.items():
        _, error = call("train", lambda: ps.train(robot, targets=5, **{name: value}))  # noqa: B023
        assert error is not None and message in str(error), (name, error)
    assert np.isfinite(robot.lower).all()
