"""The executor seam of the experiment runner: ``--executor`` and ``--address`` parsed and
refused before any work, Ray named as an extra when it is missing, and Ray imported only
when the Ray executor has a trial to send (the Ray runs themselves:
``tests/integration/test_ray_executor.py``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from mantagrid.configuration import validate
from mantagrid.errors import ConfigError, MissingExtraError
from mantagrid.experiments.executors import (
    ExecutorSpec,
    LocalExecutor,
    check_address,
    executor_spec,
    make_executor,
)
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.rows import complete_row, row_path, stored_row
from mantagrid.experiments.runner import run_trials
from mantagrid.experiments.trials import Trial

SRC = Path(__file__).resolve().parents[2] / "src"


@pytest.mark.parametrize(
    "address",
    ["local", "auto", "127.0.0.1:6379", "head-node.lab:6379", "ray://head:10001", "ray://[::1]:1"],
)
def test_addresses_ray_can_be_pointed_at(address: str) -> None:
    assert check_address(address) == address
    assert ExecutorSpec("ray", address).address == address


@pytest.mark.parametrize(
    "address",
    ["", "head", "ray://head", "ray://:10001", "head:0", "head:65536", "http://head:80", "a b:1"],
)
def test_bad_addresses_are_one_line_naming_the_forms(address: str) -> None:
    with pytest.raises(ConfigError, match=r"^--address: give local, auto, HOST:PORT") as err:
        check_address(address)
    assert "\n" not in str(err.value) and repr(address) in str(err.value)


def test_bad_executor_and_an_address_without_ray_are_refused() -> None:
    with pytest.raises(ConfigError, match=r"--executor: local or ray, not 'dask'"):
        ExecutorSpec("dask")
    with pytest.raises(ConfigError, match=r"--address is for --executor ray"):
        ExecutorSpec("local", "auto")


def test_only_ray_without_an_address_starts_a_local_instance() -> None:
    assert ExecutorSpec("ray").starts_local_instance
    assert ExecutorSpec("ray", "local").starts_local_instance
    assert not ExecutorSpec("ray", "auto").starts_local_instance
    assert not ExecutorSpec("local").starts_local_instance


def test_ray_missing_is_named_as_the_cluster_extra(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "ray", None)  # find_spec answers None: not installed
    with pytest.raises(MissingExtraError, match=r"pip install 'mantagrid\[cluster\]'"):
        executor_spec("ray")
    assert executor_spec("local") == ExecutorSpec()  # the local executor needs nothing


def test_the_experiment_options_carry_the_executor() -> None:
    options = validate(ExperimentOptions, {"executor": "ray", "address": "auto"}, "options")
    assert options.executor_spec() == ExecutorSpec("ray", "auto")
    assert validate(ExperimentOptions, {}, "options").executor_spec() == ExecutorSpec()
    with pytest.raises(ConfigError, match=r"^options: .*--address is for --executor ray"):
        validate(ExperimentOptions, {"address": "auto"}, "options")
    with pytest.raises(ConfigError, match=r"^options: executor: Input should be 'local' or"):
        validate(ExperimentOptions, {"executor": "dask"}, "options")


def test_make_executor_does_not_connect() -> None:
    assert isinstance(make_executor(ExecutorSpec(), 2), LocalExecutor)
    with pytest.raises(Exception, match="jobs must be >= 1"):
        LocalExecutor(0)


def _row(trial: Trial, runs_dir: Path) -> dict[str, object]:
    return {"value": trial.params["x"] * 2, "runs": runs_dir}


def test_a_row_is_the_trial_its_result_and_its_definition(tmp_path: Path) -> None:
    trial = Trial("t-1", {"x": 3}, seed=7, definition="abc")
    row = complete_row(_row, trial, tmp_path / "runs")
    expected = {"trial": "t-1", "seed": 7, "value": 6, "runs": tmp_path / "runs"}
    assert row == {**expected, "definition": "abc"}
    assert list(row) == [*expected, "definition"]
    run_trials([trial], _row, tmp_path)
    stored = json.loads(row_path(tmp_path, "t-1").read_text())
    assert stored == {**row, "runs": str(tmp_path / "runs")}
    assert stored_row(tmp_path, trial) == stored


def test_the_cli_and_a_local_run_do_not_import_ray(tmp_path: Path) -> None:
    """``import mantagrid.cli``, a local sweep, and a Ray-executor sweep whose rows are all
    stored already (nothing to send) leave ``ray`` unimported."""
    script = textwrap.dedent(
        f"""
        import sys
        from pathlib import Path
        import mantagrid.cli
        from mantagrid.experiments.executors import ExecutorSpec, open_executor
        from mantagrid.experiments.runner import run_trials
        from mantagrid.experiments.trials import Trial

        def fn(trial, runs_dir):
            return {{"x": trial.params["x"]}}

        trials = [Trial(f"t{{k}}", {{"x": k}}) for k in range(3)]
        out = Path({str(tmp_path)!r})
        run_trials(trials, fn, out, show_progress=False)
        with open_executor(ExecutorSpec("ray"), 2) as executor:
            rows = run_trials(trials, fn, out, show_progress=False, executor=executor)
        assert [r["x"] for r in rows] == [0, 1, 2], rows
        print("ray" in sys.modules)
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
        env={**os.environ, "PYTHONPATH": str(SRC)},
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "False"


def test_an_address_where_nothing_answers_is_one_line_at_once(tmp_path: Path) -> None:
    """Ray retries such an address for minutes; the executor asks the port first."""
    import socket

    from mantagrid.errors import ClusterError
    from mantagrid.experiments.ray_executor import RayExecutor

    with socket.socket() as server:  # a port that was free: nothing listens on it now
        server.bind(("127.0.0.1", 0))
        port = server.getsockname()[1]
    for address in (f"127.0.0.1:{port}", f"ray://127.0.0.1:{port}"):
        with pytest.raises(ClusterError, match=r"nothing accepts connections there") as err:
            RayExecutor(1, address).run([Trial("t", {})], _row, tmp_path, lambda t, r: None)
        assert str(err.value).startswith(f"--address {address}: ")
    assert not (tmp_path / "rows").exists()
