"""The executor registry, the in-process executor, and the package without the engine installed."""

from __future__ import annotations

import argparse
import json
import os
import socket
import subprocess
import sys
from pathlib import Path

import pytest

import powercube_snac as ps
from engine_workload import comparable, jobs
from powercube_snac.engine import (
    CLUSTER_VARIABLE,
    ENGINE_MISSING,
    INSTALL_ENGINE,
    InProcess,
    add_engine_options,
    available_executors,
    executor_from_args,
    make_executor,
    run_jobs,
)

TESTS = Path(__file__).parent
#: Runs the sweep of engine_workload with Dask distributed made unimportable: the real ImportError path.
WITHOUT_ENGINE = (
    "import sys; sys.modules['distributed'] = None; sys.modules['dask'] = None; "
    "import engine_workload, powercube_snac.engine as e; print(e.available_executors()); "
    "sys.exit(engine_workload.main())"
)


def append_one(items: list[int]) -> int:
    items.append(1)
    return len(items)


def test_in_process_runs_each_call_on_a_copy_in_item_order() -> None:
    shared: list[int] = []
    assert InProcess().map(append_one, [shared, shared, [5, 5]]) == [1, 1, 3]
    assert shared == []


def test_in_process_refuses_what_a_worker_could_not_receive() -> None:
    with pytest.raises(AttributeError, match="Can't pickle local object"):
        InProcess().map(append_one, [lambda: None])


@pytest.mark.skipif(ENGINE_MISSING is not None, reason="the distributed extra is not installed")
def test_the_registry_lists_both_executors() -> None:
    assert available_executors() == ["in-process", "dask"]


def test_an_unknown_executor_names_the_known_ones() -> None:
    with pytest.raises(
        ps.UnknownNameError, match="unknown executor 'ray'; valid executors: dask, in-process"
    ):
        make_executor("ray")


def test_in_process_takes_no_workers_and_ignores_the_cluster_variable(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    with pytest.raises(ps.InvalidInputError, match="no address or workers"):
        make_executor("in-process", workers=2)
    monkeypatch.setenv(CLUSTER_VARIABLE, "tcp://127.0.0.1:1")
    assert make_executor("in-process").describe() == "in-process: 1 worker (this process)"


def _options(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    add_engine_options(parser)
    return parser.parse_args(argv)


def test_in_process_option_takes_no_cluster() -> None:
    with pytest.raises(ps.InvalidInputError, match="--in-process runs here"):
        executor_from_args(_options("--in-process", "--workers", "2"))
    assert executor_from_args(_options("--in-process")).workers == 1


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@pytest.mark.skipif(ENGINE_MISSING is not None, reason="the distributed extra is not installed")
def test_no_scheduler_at_the_address_is_a_cluster_error() -> None:
    address = f"tcp://127.0.0.1:{_free_port()}"
    with pytest.raises(ps.exceptions.ClusterError, match=f"no Dask scheduler answers at {address}"):
        ps.engine.EXECUTORS["dask"](address, timeout=1.0)  # type: ignore[call-arg]
    with pytest.raises(ps.InvalidInputError, match="workers sizes a local cluster"):
        make_executor("dask", address=address, workers=2)


def _without_engine(*argv: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(TESTS), os.environ.get("PYTHONPATH", "")])}
    env.pop(CLUSTER_VARIABLE, None)
    return subprocess.run(
        [sys.executable, "-c", WITHOUT_ENGINE, *argv], env=env, capture_output=True, text=True, timeout=300
    )


def test_without_the_engine_everything_runs_in_process_with_one_line_saying_so(tmp_path: Path) -> None:
    out = tmp_path / "results.json"
    done = _without_engine("--jobs", "3", "--runs", "2", "--steps", "20", "--json", str(out))
    assert done.returncode == 0, done.stderr
    assert done.stdout == "['in-process']\n"
    lines = done.stderr.splitlines()
    assert lines == [
        f"warning: running in-process on 1 core; the parallel engine is not installed: `{INSTALL_ENGINE}` "
        "runs on every core"
    ]
    expected = [comparable(r) for r in run_jobs(jobs(3, runs=2, steps=20), executor=InProcess())]
    assert json.loads(out.read_text()) == json.loads(json.dumps(expected))


def test_without_the_engine_a_cluster_is_an_error_saying_how_to_install_it(tmp_path: Path) -> None:
    done = _without_engine("--workers", "2", "--json", str(tmp_path / "x.json"))
    assert done.returncode == 2
    (line,) = done.stderr.splitlines()
    assert line.startswith(
        "error: the parallel engine (Dask distributed) is not installed "
        "(ModuleNotFoundError: import of distributed halted"
    )
    assert line.endswith(
        f"and a local cluster of 2 workers needs it; `{INSTALL_ENGINE}` and run it again, or run "
        "in-process (leave the cluster options out)"
    )
