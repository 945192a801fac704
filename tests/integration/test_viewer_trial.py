"""``mantagrid experiment NAME --trial KEY --view``: one experiment trial, run inside
``watching``, is shown in the viewer (no browser) — every episode of the trial, on one
viewer per platform, with the routes its programs announce."""

from __future__ import annotations

import json
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest

from mantagrid.experiments import get_experiment
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.single import run_single_trial, trial_keys
from mantagrid.runtime.watch import watching

viser = pytest.importorskip("viser")

from mantagrid.viewer.trial_watch import TrialViewer  # noqa: E402

pytestmark = pytest.mark.sim


@pytest.fixture
def server() -> Iterator[Any]:
    srv = viser.ViserServer(host="127.0.0.1", port=0, verbose=False)
    try:
        yield srv
    finally:
        srv.stop()


def _options(out: Path) -> ExperimentOptions:
    return ExperimentOptions(quick=True, backend="surface", out_dir=out, show_progress=False)


def test_a_passing_trial_is_shown_episode_by_episode(server: Any, tmp_path: Path) -> None:
    experiment = get_experiment("passing")
    options = _options(tmp_path)
    key = trial_keys(experiment, options)[0]
    factory = TrialViewer(server, speed=None)
    with watching(factory):
        row = run_single_trial(experiment, options, key)
    viewer = factory.viewer
    assert viewer is not None
    # M0 -> M2 -> M0: two reach legs (episodes) on one platform, one viewer for both
    assert factory.episodes >= 2
    assert viewer.object_names == [row["object"]]
    assert viewer.steps >= 20
    assert viewer.scene.route_lines, "the legs' route events draw a route"
    factory.close()
    assert viewer.closed


def test_the_command_shows_one_trial_and_prints_its_row(tmp_path: Path) -> None:
    out = tmp_path / "exp"
    base = [sys.executable, "-m", "mantagrid.cli", "experiment", "passing", "--quick"]
    base += ["--backend", "surface", "--out", str(out), "--no-progress"]
    keys = subprocess.run([*base, "--list-trials"], capture_output=True, text=True, check=True)
    key = keys.stdout.split()[0]
    done = subprocess.run(
        [*base, "--trial", key, "--view", "--port", "0", "--speed", "max"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert "viewer: http://127.0.0.1:" in done.stderr
    row = json.loads(done.stdout)
    assert row["trial"] == key and (out / "rows" / f"{key}.json").is_file()
    refused = subprocess.run([*base, "--view"], capture_output=True, text=True)
    assert refused.returncode == 2 and "--view shows one trial" in refused.stderr
