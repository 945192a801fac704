"""Draw the learning curve of a training run (``curve.csv``, ``baselines.csv``) as a PNG.

Two panels against timesteps: the mean return and the success rate of the fixed-seed
evaluations (the policy's mean action) and of the last 100 training episodes (actions
sampled from the policy, as PPO explores), with the random policy, the level surface and
the PID controller on the same fixed tasks as horizontal lines. Usage::

    python examples/rl/plot_curve.py [--run examples/rl/run] [--out docs/rl/learning-curve.png]
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path
from typing import Any

BASELINE_STYLE = {
    "random": ("tab:red", "--"),
    "level": ("tab:gray", ":"),
    "pid": ("tab:green", "-."),
}


def read_rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as handle:
        return list(csv.DictReader(handle))


def plot(run: Path, out: Path, title: str | None = None, marks: tuple[int, ...] = ()) -> Path:
    """Write the figure of the run folder ``run`` to ``out`` (``marks``: timesteps where a
    training session was resumed, drawn as vertical lines)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter

    curve = read_rows(run / "curve.csv")
    baselines = read_rows(run / "baselines.csv")
    if not curve:
        raise SystemExit(f"error: {run / 'curve.csv'} has no rows")
    steps = [int(r["timesteps"]) for r in curve]
    figure = Figure(figsize=(9, 3.6), layout="constrained")
    FigureCanvasAgg(figure)
    panels: list[tuple[Any, str, str]] = [
        (figure.add_subplot(1, 2, 1), "eval_mean_return", "mean_return"),
        (figure.add_subplot(1, 2, 2), "eval_success_rate", "success_rate"),
    ]
    trained = [r for r in curve if r["train_mean_return"] != ""]
    for axes, column, baseline_column in panels:
        axes.plot(
            steps,
            [float(r[column]) for r in curve],
            "o-",
            color="tab:blue",
            label="PPO, mean action (fixed tasks)",
        )
        train_column = column.replace("eval_", "train_")
        axes.plot(
            [int(r["timesteps"]) for r in trained],
            [float(r[train_column]) for r in trained],
            "s-",
            color="tab:purple",
            alpha=0.6,
            markersize=3,
            label="PPO, sampled actions (last 100 training episodes)",
        )
        for row in baselines:
            color, style = BASELINE_STYLE.get(row["policy"], ("black", "--"))
            axes.axhline(float(row[baseline_column]), color=color, ls=style, label=row["policy"])
        axes.set_xlabel("training timesteps (0.1 s each)")
        axes.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x / 1000:g}k"))
        axes.grid(alpha=0.3)
    for mark in marks:
        for axes, _, _ in panels:
            axes.axvline(mark, color="black", lw=0.8, alpha=0.4)
        panels[1][0].annotate(
            " resumed", (mark, 0.98), fontsize=7, va="top", color="black", alpha=0.6
        )
    panels[0][0].set_ylabel("mean episode return")
    panels[1][0].set_ylabel("success rate (executor's rule)")
    panels[1][0].set_ylim(-0.05, 1.05)
    panels[0][0].legend(loc="lower right", fontsize=7)
    wall = float(curve[-1]["wall_s"])
    figure.suptitle(
        title
        or f"PPO on ReachTilt 1x1 (surface backend): {len(read_rows(run / 'curve.csv'))} "
        f"evaluations of {baselines[0]['episodes']} fixed tasks, {wall / 60:.0f} min wall",
        fontsize=10,
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(out, dpi=110)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", type=Path, default=Path("examples/rl/run"))
    parser.add_argument("--out", type=Path, default=Path("docs/rl/learning-curve.png"))
    parser.add_argument("--title", default=None)
    parser.add_argument(
        "--mark", type=int, action="append", default=[], help="timesteps of a resume"
    )
    args = parser.parse_args(argv)
    for name in ("curve.csv", "baselines.csv"):
        if not (args.run / name).is_file():
            parser.error(f"no {name} in {args.run}: run examples/rl/train_ppo.py --out {args.run}")
    print(plot(args.run, args.out, args.title, tuple(args.mark)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
