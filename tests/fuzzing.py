"""What the fuzz suites (``tests/test_fuzz_*.py``) share: settings, strategies and the input count.

Every example an entry point is called with is counted in :data:`TRIED`; with
``PCSNAC_FUZZ_REPORT=FILE`` the session writes the counts there as JSON
(``conftest.pytest_sessionfinish``), the README's "inputs tried" figures.
"""

from __future__ import annotations

import contextlib
import io
import warnings
from collections import Counter
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

import powercube_snac as ps

#: Inputs tried per entry point in this session.
TRIED: Counter[str] = Counter()


def fuzz(examples: int) -> settings:
    """Hypothesis settings of a fuzz test: ``examples`` inputs, seeded (derandomised), no database.

    The same inputs on every run, so the counts in the README are reproducible.
    """
    return settings(
        max_examples=examples,
        deadline=None,
        derandomize=True,
        database=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
    )


def call(entry: str, function: Callable[[], Any]) -> tuple[Any, ps.PowercubeSnacError | None]:
    """Count one input to ``entry`` and call it: ``(result, None)`` or ``(None, the package error)``.

    Any other exception escapes and fails the test, as it should.
    """
    TRIED[entry] += 1
    try:
        return function(), None
    except ps.PowercubeSnacError as exc:
        return None, exc


def run_main(main: Callable[[Sequence[str] | None], int], argv: list[str]) -> tuple[int, str, str]:
    """A command's ``main(argv)`` in this process: ``(exit status, stdout, stderr)``."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            status = main(argv)
        except SystemExit as exc:  # argparse's way out
            status = int(exc.code) if isinstance(exc.code, int) else 1
    return status, out.getvalue(), err.getvalue()


_DTYPES = [np.float64, np.float32, np.float16, np.int64, np.int8, np.uint8, np.bool_, np.complex128]


def anything_like_a_vector(size: int) -> st.SearchStrategy[object]:
    """Arrays of any shape and dtype (NaN, inf, huge), lists, scalars, 0-d arrays, strings, None."""
    specials = st.floats(allow_nan=True, allow_infinity=True)
    return st.one_of(
        hnp.arrays(np.float64, size, elements=specials),  # the right shape, any float
        hnp.arrays(np.float64, size, elements=st.floats(-1e6, 1e6)),  # right shape, far out
        hnp.arrays(
            st.sampled_from(_DTYPES), hnp.array_shapes(min_dims=0, max_dims=3, min_side=0, max_side=size + 2)
        ),
        st.lists(st.one_of(specials, st.integers(-(10**20), 10**20)), min_size=0, max_size=size + 2),
        st.lists(st.one_of(st.none(), st.text(max_size=3), specials, st.complex_numbers()), max_size=size),
        st.one_of(specials, st.integers(), st.text(max_size=8), st.none(), st.binary(max_size=8)),
        hnp.arrays(np.float64, (), elements=specials),
    )


def overflows(vector: np.ndarray) -> bool:
    """Whether the squared norm of a finite ``vector`` overflows (the package refuses it)."""
    with np.errstate(over="ignore"):
        return not np.isfinite(np.dot(vector, vector))


def as_finite_vector(value: object, size: int) -> np.ndarray | None:
    """The oracle: ``value`` as a finite real vector of ``size`` if it is one, else ``None``."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            if np.iscomplexobj(value):
                return None
            vector = np.asarray(value, dtype=float)
        except (TypeError, ValueError, OverflowError):
            return None
    return vector if vector.shape == (size,) and np.isfinite(vector).all() else None
