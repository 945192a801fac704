"""Trials on Ray: a local Ray cluster on loopback (started once for the module), the quick
timed directional trials on the surface backend through ``--executor ray``, compared with
the local executor's rows, resumed, and an interrupted Ray sweep.

Rows must be the same JSON whichever executor ran them, except :data:`BY_NATURE`: the run
folder's path (its name starts with the wall-clock time the trial started, and it lies
under each run's own ``--out``).
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")  # ports on 127.0.0.1
os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
ray = pytest.importorskip("ray")

from mantagrid.experiments import get_experiment  # noqa: E402
from mantagrid.experiments.executors import ExecutorSpec, open_executor  # noqa: E402
from mantagrid.experiments.options import ExperimentOptions  # noqa: E402
from mantagrid.experiments.runner import run_experiment, run_trials  # noqa: E402
from mantagrid.experiments.trials import Trial  # noqa: E402
from mantagrid.interrupts import deferred, stop_on_signals  # noqa: E402

pytestmark = pytest.mark.sim
ray.cloudpickle.register_pickle_by_value(sys.modules[__name__])  # _slow, in Ray's workers

BY_NATURE = ("run_dir",)
"""Row fields that differ between two runs by nature: a path with the start's clock time."""
EXPERIMENT = "directional"
SRC = Path(__file__).resolve().parents[2] / "src"


@pytest.fixture(scope="module")
def cluster() -> Iterator[str]:
    """A local Ray cluster with 2 CPUs, its ports on loopback; its GCS address."""
    before = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(
        p for p in (str(SRC), before or "") if p
    )  # the cluster's workers import this checkout's mantagrid
    try:
        ray.init(num_cpus=2, include_dashboard=False, _node_ip_address="127.0.0.1")
        yield str(ray.get_runtime_context().gcs_address)
    finally:
        ray.shutdown()
        if before is None:
            del os.environ["PYTHONPATH"]
        else:
            os.environ["PYTHONPATH"] = before


def options(out: Path, **more: Any) -> ExperimentOptions:
    return ExperimentOptions(
        quick=True, backend="surface", mode="timed", out_dir=out, show_progress=False, **more
    )


def rows_of(out: Path) -> dict[str, dict[str, Any]]:
    return {p.name: json.loads(p.read_text()) for p in sorted((out / "rows").glob("*.json"))}


def without(row: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in row.items() if k not in BY_NATURE}


def run_folders(out: Path) -> list[str]:
    """The run folders' names without their leading time stamp."""
    return sorted(p.name.split("-", 1)[1] for p in (out / "runs").iterdir())


def test_the_cluster_is_on_loopback(cluster: str) -> None:
    assert cluster.startswith("127.0.0.1:")
    assert {node["NodeManagerAddress"] for node in ray.nodes()} == {"127.0.0.1"}


def test_rows_through_ray_are_the_local_executors_then_a_resume_runs_nothing(
    cluster: str, tmp_path: Path
) -> None:
    ray_out, local_out = tmp_path / "ray", tmp_path / "local"
    command = [
        sys.executable,
        "-m",
        "mantagrid.cli",
        "experiment",
        EXPERIMENT,
        "--quick",
        "--backend",
        "surface",
        "--mode",
        "timed",
        "--no-progress",
        "--executor",
        "ray",
        "--address",
        cluster,
        "--jobs",
        "2",
        "--out",
        str(ray_out),
    ]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, done.stderr
    run_experiment(get_experiment(EXPERIMENT), options(local_out))

    through_ray, local = rows_of(ray_out), rows_of(local_out)
    assert list(through_ray) == list(local) and len(local) == 3
    for name, row in local.items():
        assert without(through_ray[name]) == without(row), name
        assert set(through_ray[name]) == set(row)
        for field in BY_NATURE:  # each in its own run's folder, where the local one puts it
            assert Path(through_ray[name][field]).parent == ray_out / "runs"
            assert Path(row[field]).parent == local_out / "runs"
    assert run_folders(ray_out) == run_folders(local_out)

    stamps = {p: p.stat().st_mtime_ns for p in (ray_out / "rows").iterdir()}
    folders = sorted((ray_out / "runs").iterdir())
    again = options(ray_out, executor="ray", address=cluster, jobs=2)
    with open_executor(again.executor_spec(), again.jobs) as executor:
        report = run_experiment(get_experiment(EXPERIMENT), again, executor)
    assert report.table_markdown
    assert {p: p.stat().st_mtime_ns for p in (ray_out / "rows").iterdir()} == stamps
    assert sorted((ray_out / "runs").iterdir()) == folders  # no trial ran


def test_surface_calibration_fits_through_ray_give_the_one_process_parameters(
    cluster: str, tmp_path: Path
) -> None:
    """``surface calibrate --executor ray``: each object's trajectory fit a Ray task; the
    merged parameters and fits are those of the fits in one process (1x1, two objects)."""
    from mantagrid.calibration.surface import (
        Calibration,
        _fit_objects_here,
        fit_objects_as_trials,
    )
    from mantagrid.layout import Layout
    from mantagrid.platform.surface.config import SurfaceConfig
    from mantagrid.surface.params import SurfaceParams

    layout, objects, config = Layout.from_grid("1x1"), ["sphere", "puck"], SurfaceConfig()
    base = SurfaceParams()
    here = Calibration(base, None, [])  # the shape stage is not part of this
    expected = _fit_objects_here(layout, objects, base, config, here, lambda m: None)
    shipped = Calibration(base, None, [])
    with open_executor(ExecutorSpec("ray", cluster), jobs=2) as executor:
        params = fit_objects_as_trials(
            "1x1", objects, base, config, executor, tmp_path, shipped, lambda m: None
        )
    assert params.model_dump() == expected.model_dump()
    for a, b in zip(shipped.trajectories, here.trajectories, strict=True):
        scalars = ("object_name", "ramp_slope", "damping_per_s", "friction")
        assert [getattr(a, k) for k in scalars] == [getattr(b, k) for k in scalars]
        assert (a.rmse_undamped_m, a.rmse_fitted_m) == (b.rmse_undamped_m, b.rmse_fitted_m)
        assert (a.fabric_track == b.fabric_track).all()
        assert (a.surface_track == b.surface_track).all()
    assert len(shipped.trajectories) == 2
    assert sorted(p.name for p in (tmp_path / "rows").iterdir()) == [
        "object-puck.json",
        "object-sphere.json",
    ]


def _slow(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    """A trial that marks its start, then runs until stopped (and marks how it ended); each
    step deferred as the episode loop's control periods are, so a stop that arrives in one
    is raised again when it ends."""
    runs_dir.mkdir(parents=True, exist_ok=True)
    (runs_dir / f"{trial.key}.started").write_text("")
    try:
        for _ in range(600):
            with deferred():
                time.sleep(0.1)
    except KeyboardInterrupt:
        (runs_dir / f"{trial.key}.interrupted").write_text("")
        raise
    return {"done": True}


def test_a_stopped_ray_sweep_cancels_the_queued_trials_and_stores_no_row(
    cluster: str, tmp_path: Path
) -> None:
    trials = [Trial(f"slow-{k}", {}) for k in range(4)]
    runs = tmp_path / "runs"

    def stop_when_started() -> None:
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline and not list(runs.glob("*.started")):
            time.sleep(0.1)
        os.kill(os.getpid(), signal.SIGTERM)

    stopper = threading.Thread(target=stop_when_started, daemon=True)
    with (
        stop_on_signals(),
        open_executor(ExecutorSpec("ray", cluster), jobs=1) as executor,
        pytest.raises(KeyboardInterrupt),
    ):
        stopper.start()
        run_trials(trials, _slow, tmp_path, show_progress=False, executor=executor)
    stopper.join()
    assert sorted(p.name for p in runs.iterdir()) == ["slow-0.interrupted", "slow-0.started"]
    assert not list((tmp_path / "rows").glob("*"))  # no half-made row, none for the queue
