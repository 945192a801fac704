"""``mantagrid reproduce`` end to end on the surface backend (fast): one quick part through
the real command, then again: the second run runs no trial and writes the same report."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.sim

PART = "directional-timed"


def reproduce(out: Path) -> subprocess.CompletedProcess[str]:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "mantagrid.cli",
            "reproduce",
            "--quick",
            "--backend",
            "surface",
            "--part",
            PART,
            "--jobs",
            "2",
            "--no-progress",
            "--out",
            str(out),
        ],
        capture_output=True,
        text=True,
        timeout=600,
        check=False,
    )


def test_reproduce_a_quick_part_then_resume_without_running_a_trial(tmp_path: Path) -> None:
    out = tmp_path / "repro"
    first = reproduce(out)
    assert first.returncode == 0, first.stderr
    rows = sorted((out / PART / "rows").glob("*.json"))
    assert [r.stem for r in rows] == [
        f"surface-timed-sphere-{d}" for d in ("center", "left", "right")
    ]
    record = json.loads((out / "run.json").read_text())
    assert record["trials_run"] == 3 and record["trials_reused"] == 0
    lines = first.stdout.splitlines()
    assert f"wrote {out / 'report.md'}" in lines and f"wrote {out / 'report.html'}" in lines
    summary = lines[-1]
    assert summary.endswith("not measured)") and " claims hold (" in summary
    report = (out / "report.md").read_text()
    assert f"**{summary}**" in report
    assert "### directional-timed-sphere" in report and "- backend: surface" in report
    page = (out / "report.html").read_text()
    assert 'src="data:image/png;base64,' in page  # the directional figure, embedded

    stamps = {r: r.stat().st_mtime_ns for r in rows}
    runs = sorted((out / PART / "runs").iterdir())
    second = reproduce(out)
    assert second.returncode == 0, second.stderr
    assert "resuming: 3 of 3 trials already done" in second.stdout
    assert json.loads((out / "run.json").read_text())["trials_run"] == 0
    assert {r: r.stat().st_mtime_ns for r in rows} == stamps  # no row written again
    assert sorted((out / PART / "runs").iterdir()) == runs  # no new run folder
    assert (out / "report.md").read_text() == report
    assert (out / "report.html").read_text() == page
    assert second.stdout.splitlines()[-1] == summary
