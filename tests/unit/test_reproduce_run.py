"""A reproduction stopped mid-part (Ctrl-C, SIGTERM) resumes where it stopped: the stored
trials are not run again, and it says how many were done (a stand-in experiment)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import ExperimentReport, ReportContext
from mantagrid.experiments.trials import Trial
from mantagrid.reproduce import plan as plan_module
from mantagrid.reproduce.plan import Part, RunSettings
from mantagrid.reproduce.run import reproduce


class Stub:
    """Three trials of the object passing part; raises KeyboardInterrupt on ``stop_at``."""

    name = "passing"

    def __init__(self) -> None:
        self.ran: list[str] = []
        self.stop_at: str | None = None

    def trials(self, options: ExperimentOptions) -> list[Trial]:
        return [
            Trial(f"t{k}", {"object": "sphere", "mode": "timed", "grid": "2x2"}, k)
            for k in range(3)
        ]

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]:
        if trial.key == self.stop_at:
            raise KeyboardInterrupt
        self.ran.append(trial.key)
        leg = [[x / 10, 0.001 * trial.seed] for x in range(11)]
        return {**trial.params, "success": True, "legs": [leg, leg]}

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport:
        return ExperimentReport(self.name, "")

    def command(self, options: ExperimentOptions) -> str:
        return "stub"


def test_a_stopped_reproduction_resumes_where_it_stopped(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    stub = Stub()
    monkeypatch.setattr(plan_module, "PARTS", (Part("passing-timed", "passing", "Passing"),))
    monkeypatch.setattr(plan_module, "get_experiment", lambda name: stub)
    settings = RunSettings(out_dir=tmp_path, show_progress=False)
    said: list[str] = []

    stub.stop_at = "t1"
    with pytest.raises(KeyboardInterrupt):
        reproduce(settings, said.append)
    assert stub.ran == ["t0"]
    assert said[-1].startswith("stopped in part 1/1 (passing-timed): 1 of 3 trials done")
    assert not (tmp_path / "report.md").exists()

    stub.stop_at, said[:] = None, []
    done = reproduce(settings, said.append)
    assert stub.ran == ["t0", "t1", "t2"]  # t0 not again
    assert "resuming: 1 of 3 trials already done (their rows are kept)" in said
    assert done.trials_run == 2 and done.trials_reused == 1
    assert json.loads((tmp_path / "run.json").read_text())["trials_run"] == 2
    verdicts = {r.claim.id: r.judgement.verdict for r in done.results}
    assert verdicts["passing-timed-sphere"] == "holds"  # three straight legs 1 mm apart
    assert verdicts["passing-timed-puck"] == "not measured"
