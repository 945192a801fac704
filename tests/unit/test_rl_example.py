"""The learning example's pieces run (examples/rl/): a few hundred steps of PPO, the curve
and baselines it writes, the evaluation of the saved model beside the PID, the figure, and
the one-line error when the ``learn`` extra is missing. Skipped without the extra."""

from __future__ import annotations

import csv
import importlib
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

EXAMPLES = Path(__file__).resolve().parents[2] / "examples" / "rl"
HAVE_LEARN = all(
    importlib.util.find_spec(name) is not None
    for name in ("stable_baselines3", "gymnasium", "mujoco")
)
needs_learn = pytest.mark.skipif(
    not HAVE_LEARN, reason="needs the learn extra: pip install 'mantagrid[learn]'"
)


def _example(name: str, monkeypatch: pytest.MonkeyPatch) -> ModuleType:
    monkeypatch.syspath_prepend(str(EXAMPLES))
    if name in sys.modules:
        return importlib.reload(sys.modules[name])
    return importlib.import_module(name)


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def test_a_missing_extra_is_one_line_naming_the_install(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    reach_task = _example("reach_task", monkeypatch)
    real = importlib.util.find_spec
    monkeypatch.setattr(
        importlib.util,
        "find_spec",
        lambda name, *a: None if name == "stable_baselines3" else real(name, *a),
    )
    with pytest.raises(SystemExit) as exit_info:
        reach_task.require_learn()
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("error: ") and "pip install 'mantagrid[learn]'" in err
    assert "stable_baselines3" in err


@pytest.mark.sim
@needs_learn
def test_training_evaluation_and_plot_run(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    train_ppo = _example("train_ppo", monkeypatch)
    evaluate = _example("evaluate", monkeypatch)
    plot_curve = _example("plot_curve", monkeypatch)
    run = tmp_path / "run"
    train_ppo.main(
        [
            *("--timesteps", "256", "--eval-every", "256", "--n-steps", "128"),
            *("--batch-size", "64", "--curve-episodes", "1", "--out", str(run)),
        ]
    )
    curve = _rows(run / "curve.csv")
    assert [int(r["timesteps"]) for r in curve] == [0, 256]
    assert int(curve[-1]["train_episodes"]) >= 1
    assert 0.0 <= float(curve[-1]["eval_success_rate"]) <= 1.0
    baselines = {r["policy"]: r for r in _rows(run / "baselines.csv")}
    assert sorted(baselines) == ["level", "pid", "random"]
    # the PID through the tilt actions reaches the curve's first task; level stays put
    assert float(baselines["pid"]["success_rate"]) == 1.0
    assert float(baselines["level"]["mean_return"]) == pytest.approx(0.0, abs=1e-6)
    assert (run / "model.zip").is_file()

    episodes = tmp_path / "episodes.csv"
    summaries = evaluate.evaluate(
        evaluate.parse_args(
            ["--model", str(run / "model.zip"), "--episodes", "2", "--csv", str(episodes)]
        )
    )
    assert sorted(summaries) == sorted(evaluate.POLICIES)
    assert all(s.episodes == 2 for s in summaries.values())
    assert summaries["pid"].success_rate == 1.0
    rows = _rows(episodes)
    assert [r["seed"] for r in rows if r["policy"] == "ppo"] == ["20000", "20001"]
    assert "| pid | 2 | 100% |" in capsys.readouterr().out

    png = plot_curve.plot(run, tmp_path / "curve.png")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@needs_learn
def test_evaluate_refuses_a_missing_model(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    evaluate = _example("evaluate", monkeypatch)
    with pytest.raises(SystemExit) as exit_info:
        evaluate.parse_args(["--model", str(tmp_path / "none.zip")])
    assert exit_info.value.code == 2
