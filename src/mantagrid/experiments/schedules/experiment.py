"""The passing-schedules experiment: trials, one trial, the report."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np

from mantagrid.control.passing import passing_commands
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.protocol import ExperimentReport, ReportContext, experiment_command
from mantagrid.experiments.schedules.ladder import RUNGS, derive, ladder
from mantagrid.experiments.tables import markdown_table, write_table
from mantagrid.experiments.trials import Trial, on_options_backend, trial_platform
from mantagrid.layout import Layout
from mantagrid.objects import resolve_object
from mantagrid.platform.base import PlacedObject, Scene

OBJECTS = ("apple", "sphere", "dice", "puck", "cylinder", "cube", "egg")
STARTS = 2
"""Starts per edge: M0's centre, and one jittered within ``JITTER_M``."""
JITTER_M = 0.03
"""The centring's tolerance is 0.04 m: a pass starts anywhere within a few centimetres."""
SETTLE_S = 1.0
LOST_EVENTS = ("object_off_platform", "object_below_fabric")


def start_offset(seed: int) -> tuple[float, float]:
    """Seed 0: the centre; others: a point uniform in the disc of radius ``JITTER_M``."""
    if seed == 0:
        return (0.0, 0.0)
    rng = np.random.default_rng(1000 + seed)
    radius = JITTER_M * math.sqrt(rng.uniform())
    angle = rng.uniform(0.0, 2.0 * math.pi)
    return (radius * math.cos(angle), radius * math.sin(angle))


class PassingSchedules:
    """Every rung of Algorithm 1's ladder, once per object, edge and start."""

    name = "passing-schedules"

    def command(self, options: ExperimentOptions) -> str:
        return experiment_command(self.name, options)

    def trials(self, options: ExperimentOptions) -> list[Trial]:
        objects = ("sphere",) if options.quick else OBJECTS
        rungs = range(0, RUNGS, 3) if options.quick else range(RUNGS)
        starts = 1 if options.quick else min(STARTS, options.repeats or STARTS)
        layout = Layout(2, 2)
        edges = (1,) if options.quick else (1, layout.cols)
        trials = [
            Trial(
                f"{obj}-r{rung}-m{dst}-s{seed}",
                {"grid": "2x2", "object": obj, "rung": rung, "dst": dst},
                seed,
            )
            for obj in objects
            for rung in rungs
            for dst in edges
            for seed in range(starts)
        ]
        return on_options_backend(trials, options)

    def run_trial(self, trial: Trial, runs_dir: Path) -> dict[str, Any]:
        layout = Layout.from_grid(str(trial.params["grid"]))
        schedule = ladder()[int(trial.params["rung"])]
        src, dst = 0, int(trial.params["dst"])
        spec = resolve_object(str(trial.params["object"]))
        cx, cy = layout.module_center(src)
        ox, oy = start_offset(trial.seed)
        events: list[str] = []
        crossed_at: float | None = None
        with trial_platform(trial, layout) as platform:
            obs = platform.reset(Scene((PlacedObject(spec, cx + ox, cy + oy),), seed=trial.seed))
            period = platform.control_period_s
            level = platform.level()
            for _ in range(int(round(SETTLE_S / period))):
                obs = platform.apply(level)
            t0 = obs.time_s
            slope = passing_commands(layout, src, dst, schedule.h_raise_m)
            raise_steps = max(1, int(round(schedule.t_raise_s / period)))
            settle_steps = max(1, int(round(schedule.t_settle_s / period)))
            for k in range(raise_steps + settle_steps):
                obs = platform.apply(slope if k < raise_steps else level)
                events += [e.kind for e in obs.events]
                pose = obs.objects[spec.name]
                if crossed_at is None and pose.valid and layout.module_at(*pose.xy) == dst:
                    crossed_at = obs.time_s - t0
            pose = obs.objects[spec.name]
            x, y = (float(v) for v in platform.true_positions()[spec.name][:2])
        module = layout.module_at(x, y)
        if any(kind in LOST_EVENTS for kind in events) or module is None:
            outcome = "lost"
        elif module == dst:
            outcome = "arrived"
        elif module == src:
            outcome = "short"
        else:
            outcome = "beyond"
        tx, ty = layout.module_center(dst)
        return {
            **trial.params,
            "seed": trial.seed,
            "h_raise_m": schedule.h_raise_m,
            "t_raise_s": schedule.t_raise_s,
            "t_settle_s": schedule.t_settle_s,
            "outcome": outcome,
            "final_error_m": math.hypot(x - tx, y - ty) if module == dst else None,
            "crossed_at_s": crossed_at,
            "tracked": bool(pose.valid),
        }

    def report(self, rows: list[dict[str, Any]], context: ReportContext) -> ExperimentReport:
        ladder_rows = []
        for obj in [o for o in OBJECTS if any(r["object"] == o for r in rows)]:
            for rung in sorted({int(r["rung"]) for r in rows if r["object"] == obj}):
                group = [r for r in rows if r["object"] == obj and int(r["rung"]) == rung]
                errors = [r["final_error_m"] for r in group if r["final_error_m"] is not None]
                ladder_rows.append(
                    {
                        "object": obj,
                        "rung": rung,
                        "h_raise_m": round(float(group[0]["h_raise_m"]), 4),
                        "t_raise_s": round(float(group[0]["t_raise_s"]), 3),
                        "attempts": len(group),
                        "arrived": sum(r["outcome"] == "arrived" for r in group),
                        "short": sum(r["outcome"] == "short" for r in group),
                        "beyond": sum(r["outcome"] == "beyond" for r in group),
                        "lost": sum(r["outcome"] == "lost" for r in group),
                        "mean_error_arrived_m": (
                            round(float(np.mean(errors)), 4) if errors else None
                        ),
                    }
                )
        derived = derive(rows)
        derived_rows = [{"object": obj, **value} for obj, value in derived.items()]
        seeds = sorted({int(r["seed"]) for r in rows})
        starts = (
            "from M0's centre"
            if seeds == [0]
            else f"from M0's centre and {len(seeds) - 1} start(s) jittered within {JITTER_M} m "
            "(the centring's tolerance is 0.04 m)"
        )
        notes = (
            f"2x2, M0 to M1 and M0 to M2, each {starts}; {SETTLE_S} s level, "
            "then the rung's slope for t_raise and level for t_settle. arrived: in the "
            "destination module at the end; short: still in M0; beyond: in another module; "
            "lost: off the sheet. The derived schedule is the first rung where every attempt "
            "arrived (Algorithm 1 from the base succeeds there at its first try from each of "
            "these starts); where none did, the rung with the most arrivals."
        )
        md, csv_path, _ = write_table(
            context.out_dir,
            "ladder",
            list(ladder_rows[0]) if ladder_rows else ["object"],
            ladder_rows,
            title="Timed passing schedules derived with Algorithm 1's ladder",
            notes=notes,
            command=context.command,
        )
        derived_md = markdown_table(
            ["object", "rung", "h_raise_m", "t_raise_s", "t_settle_s", "arrived", "attempts"],
            derived_rows,
        )
        md.write_text(md.read_text() + "\n## Derived schedules\n\n" + derived_md + "\n")
        schedules = context.out_dir / "schedules.yaml"
        _write_schedules(schedules, derived, context.command)
        return ExperimentReport(self.name, derived_md, [md, csv_path, schedules], notes)


def _write_schedules(path: Path, derived: dict[str, dict[str, Any]], command: str) -> None:
    """The derived schedules as a tuning file (``runtime.tuning.load_tuning`` reads it)."""
    import yaml

    tuning = {
        "schedules": {
            obj: {k: v[k] for k in ("h_raise_m", "t_raise_s", "t_settle_s")}
            for obj, v in derived.items()
        }
    }
    provenance = {
        "command": command,
        "rule": "the first rung of Algorithm 1's ladder at which every attempt arrived",
        "complete": {obj: bool(v["all_arrived"]) for obj, v in derived.items()},
    }
    path.write_text(yaml.safe_dump({"tuning": tuning, "provenance": provenance}, sort_keys=False))


EXPERIMENT = PassingSchedules()
