"""Signals stop a run the way Ctrl-C does: the run folder is closed as interrupted with every
row recorded so far, and the process exits with 128 + the signal number.

The end-to-end cases run ``mantagrid reach`` on the mock backend in a child process that
sends itself a real signal at a chosen control period (the mock's ``_apply`` is wrapped),
so the row count that must be on disk is known exactly.
"""

from __future__ import annotations

import errno
import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path
from typing import Any

import pytest
from typer.testing import CliRunner

from mantagrid.cli import app
from mantagrid.experiments.runner import run_trials
from mantagrid.experiments.trials import Trial
from mantagrid.interrupts import (
    Interrupted,
    deferred,
    exit_status,
    interrupted_status,
    received_signal,
    stop_on_signals,
)
from mantagrid.recording import read_metadata, read_trajectory

pytestmark = pytest.mark.skipif(os.name != "posix", reason="POSIX signals")

DRIVER = textwrap.dedent(
    """
    import os, signal, sys
    from mantagrid.platform.mock import MockPlatform

    stop_at = int(sys.argv[1])
    sig = getattr(signal, sys.argv[2])
    # a test run started in the background of a non-interactive shell inherits SIGINT
    # ignored (POSIX), and Python then keeps it ignored: give this run the usual handling
    signal.signal(signal.SIGINT, signal.default_int_handler)
    original = MockPlatform._apply
    count = [0]

    def _apply(self, applied):
        count[0] += 1
        if count[0] == stop_at:
            os.kill(os.getpid(), sig)  # arrives while this period is being applied
        return original(self, applied)

    MockPlatform._apply = _apply
    sys.argv = ["mantagrid", *sys.argv[3:]]
    from mantagrid.cli import main

    main()
    """
)


def run_stopped(
    tmp_path: Path, stop_at: int, sig: str
) -> tuple[subprocess.CompletedProcess[str], Path]:
    """``mantagrid reach`` on the mock, sent ``sig`` at control period ``stop_at``."""
    driver = tmp_path / "driver.py"
    driver.write_text(DRIVER)
    runs = tmp_path / "runs"
    args = ["reach", "--backend", "mock", "--target", "-0.25,-0.25", "--runs-dir", str(runs)]
    done = subprocess.run(
        [sys.executable, str(driver), str(stop_at), sig, *args],
        capture_output=True,
        text=True,
        timeout=120,
        check=False,
    )
    folders = list(runs.iterdir())
    assert len(folders) == 1, (done.stdout, done.stderr)
    return done, folders[0]


@pytest.mark.parametrize(
    ("sig", "status", "rows_after"),
    [("SIGTERM", 143, 0), ("SIGHUP", 129, 0), ("SIGINT", 130, -1)],
)
def test_a_signal_mid_run_keeps_every_row_and_marks_the_folder(
    tmp_path: Path, sig: str, status: int, rows_after: int
) -> None:
    stop_at = 25
    done, folder = run_stopped(tmp_path, stop_at, sig)
    assert done.returncode == status, done.stderr
    assert "Traceback" not in done.stderr
    assert f"interrupted by {sig}" in done.stderr
    assert str(folder) in done.stderr  # says where the run folder is
    metadata = read_metadata(folder)
    assert metadata["status"] == f"interrupted: {sig}"
    assert metadata["end_time"] is not None
    # The signal came inside period `stop_at`'s apply. SIGTERM/SIGHUP: that period is
    # finished and recorded (the loop defers a stop to the end of the period), and none
    # after it runs. Ctrl-C stays Python's immediate KeyboardInterrupt: that period is
    # abandoned before it is applied, and every period before it is recorded.
    assert read_trajectory(folder).num_rows == stop_at + rows_after


def test_without_a_signal_the_same_run_completes(tmp_path: Path) -> None:
    done, folder = run_stopped(tmp_path, 10**9, "SIGTERM")
    assert done.returncode == 0, done.stderr
    assert read_metadata(folder)["status"] == "completed"
    assert json.loads((folder / "summary.json").read_text())["success"] is True


def test_sigterm_in_the_block_raises_interrupted_and_the_handler_is_restored() -> None:
    before = signal.getsignal(signal.SIGTERM)
    with pytest.raises(Interrupted) as caught, stop_on_signals():
        os.kill(os.getpid(), signal.SIGTERM)
        signal.sigtimedwait([], 0)  # let the handler run
        for _ in range(1000):  # the handler runs between bytecodes
            pass
    assert caught.value.signum == signal.SIGTERM
    assert isinstance(caught.value, KeyboardInterrupt)  # every Ctrl-C handler applies
    assert received_signal() == signal.SIGTERM
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_second_signal_while_stopping_does_not_interrupt_the_cleanup() -> None:
    cleaned = False
    with pytest.raises(Interrupted), stop_on_signals():
        try:
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):
                pass
        finally:
            os.kill(os.getpid(), signal.SIGTERM)  # a scheduler's repeated TERM
            for _ in range(1000):
                pass
            cleaned = True
    assert cleaned


def test_a_signal_inside_a_deferred_block_waits_for_its_end() -> None:
    finished = False
    with pytest.raises(Interrupted) as caught, stop_on_signals():
        with deferred():
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(1000):  # the handler has run by now, and deferred the stop
                pass
            finished = True
        pytest.fail("the deferred stop must be raised when the block ends")
    assert finished
    assert caught.value.signum == signal.SIGTERM


def test_a_deferred_stop_is_not_lost_when_the_block_raises() -> None:
    with pytest.raises(Interrupted), stop_on_signals():
        try:
            with deferred():
                os.kill(os.getpid(), signal.SIGTERM)
                for _ in range(1000):
                    pass
                raise ValueError("the period failed")
        except ValueError:
            for _ in range(1000):  # a caller that handles the error still stops
                pass
        pytest.fail("the deferred stop must not be lost")


@pytest.mark.parametrize(
    ("exc", "code", "status"),
    [
        (KeyboardInterrupt(), 130, "interrupted: SIGINT"),
        (Interrupted(signal.SIGTERM), 143, "interrupted: SIGTERM"),
        (Interrupted(signal.SIGHUP), 129, "interrupted: SIGHUP"),
    ],
)
def test_exit_status_and_run_status_name_the_signal(
    exc: BaseException, code: int, status: str
) -> None:
    assert exit_status(exc) == code
    assert interrupted_status(exc) == status


def test_a_figure_that_cannot_be_written_does_not_fail_the_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import mantagrid.runtime.reach_job as reach_job

    def full_disk(*args: object, **kwargs: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(reach_job, "reach_figures", full_disk)
    runs = str(tmp_path / "runs")
    result = CliRunner().invoke(
        app,
        [
            "reach",
            "--backend",
            "mock",
            "--target",
            "-0.25,-0.25",
            "--runs-dir",
            str(runs),
            "--json",
        ],
    )
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["success"] is True
    folder = Path(report["run_dir"])
    assert read_metadata(folder)["status"] == "completed"
    summary = json.loads((folder / "summary.json").read_text())
    assert summary["figures"].startswith("failed: ")
    assert "No space left on device" in summary["figures"]
    assert not (folder / "trajectory.png").exists()


def _slow_trial(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    """Marks that it started, then waits up to 60 s; marks it if it was interrupted."""
    marks = Path(trial.params["marks"])
    (marks / f"{trial.key}.started").touch()
    try:
        for _ in range(600):
            time.sleep(0.1)
    except KeyboardInterrupt:
        (marks / f"{trial.key}.interrupted").touch()
        raise
    return {"done": True}


def test_a_signal_stops_a_parallel_sweep_without_running_its_queued_trials(
    tmp_path: Path,
) -> None:
    marks = tmp_path / "marks"
    marks.mkdir()
    trials = [Trial(f"t{i}", {"marks": str(marks)}) for i in range(4)]

    def stop_when_two_started() -> None:
        while len(list(marks.glob("*.started"))) < 2:
            time.sleep(0.05)
        os.kill(os.getpid(), signal.SIGTERM)

    sender = threading.Thread(target=stop_when_two_started, daemon=True)
    sender.start()
    with pytest.raises(Interrupted), stop_on_signals():
        run_trials(trials, _slow_trial, tmp_path / "out", jobs=2, show_progress=False)
    started = sorted(p.stem for p in marks.glob("*.started"))
    assert len(started) == 2  # the two queued trials never ran
    # the running ones were told to stop (they end as interrupted, as under Ctrl-C)
    assert sorted(p.stem for p in marks.glob("*.interrupted")) == started
    assert not list((tmp_path / "out").glob("rows/*.json"))  # nothing half-done is stored


def _fast_or_slow_trial(trial: Trial, runs_dir: Path) -> dict[str, Any]:
    if trial.params.get("fast"):
        return {"done": True}
    return _slow_trial(trial, runs_dir)


def test_an_idle_worker_of_a_stopped_sweep_ends_without_a_traceback(
    tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    marks = tmp_path / "marks"
    marks.mkdir()
    out = tmp_path / "out"
    trials = [
        Trial("fast", {"marks": str(marks), "fast": True}),
        Trial("slow", {"marks": str(marks)}),
    ]

    def stop_when_the_fast_one_is_stored() -> None:
        while not ((marks / "slow.started").exists() and (out / "rows" / "fast.json").exists()):
            time.sleep(0.05)
        time.sleep(0.3)  # the fast trial's worker is back waiting for work
        os.kill(os.getpid(), signal.SIGTERM)

    sender = threading.Thread(target=stop_when_the_fast_one_is_stored, daemon=True)
    sender.start()
    with pytest.raises(Interrupted), stop_on_signals():
        run_trials(trials, _fast_or_slow_trial, out, jobs=2, show_progress=False)
    assert (marks / "slow.interrupted").exists()
    err = capfd.readouterr().err
    assert "Traceback" not in err, err
