"""Why objects are thrown at a closed-loop hand-over, and two remedies, side by side.

At a closed-loop hand-over the pass's slope is dropped at once for the brake's commands:
the boundary under the object, held low by the pass, rises by the pass's height within a
control period (the simulated actuators follow a first-order lag with no speed limit).
Two remedies, each a variant here:

- ``speed=V``: the actuators' speed limit of the firmware (``actuator_max_speed_m_s`` /
  ``actuator.max_speed_m_s``; ``mantagrid.platform.actuator_speed``), V in m/s;
- ``blend=S``: a bumpless hand-over (``closed_loop.handover_blend_s``): over S seconds the
  pass's last heights blend into the brake's.

For each variant (``none``: neither remedy, the actuators unlimited, as both backends were
until 0.6; since 0.7 the surface backend's default is ``speed=0.15``) it runs

- **multi-object**: the multi-object experiment's cases (the paper's two with four seeds),
  objects delivered within 0.03 m, and the failures' outcomes;
- **the reach suite** (``--suite N``): the first N tasks of the randomized reach suite
  (``mantagrid experiment reach-suite``, its draws and time limits), tasks reached and
  the failures' outcomes;
- **passing** (``--passing``; ``--pass-modes`` to choose timed, closed-loop): the surface
  validation's 28 passes, each compared with the module that the draped fabric's stored
  validation row ends in (``docs/results/surface-validation-fitted/rows``, made with the
  code as it is).

on ``--backend surface`` (the draped sheet's default surface, since 0.7 with the cloth's
sideways motion) or ``--backend fabric``
(``--fabric-config``, default the fitted draped sheet), and writes ``--out``/summary.md.
Usage::

    python scripts/handover_study.py [--variants none,speed=0.15,blend=0.3]
        [--backend surface|fabric] [--cases 2x2-paper,3x3-two-spheres] [--seeds N]
        [--suite N] [--passing [--pass-modes closed-loop]] [--out docs/results/handover]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from collections import Counter
from pathlib import Path
from typing import Any

os.environ.setdefault("OMP_NUM_THREADS", "1")

from mantagrid.experiments import get_experiment
from mantagrid.experiments.multi_object.cases import CASES, SEEDS, case_tasks
from mantagrid.experiments.options import ExperimentOptions
from mantagrid.experiments.reach_suite.experiment import TIMEOUT_BASE_S, TIMEOUT_PER_HOP_S
from mantagrid.experiments.surface_validation.cases import OBJECTS, PASS_DESTINATIONS, PASS_MODES
from mantagrid.layout import Layout
from mantagrid.objects import get_object, resolve_object
from mantagrid.platform.base import Platform
from mantagrid.platform.fabric import FabricPlatform
from mantagrid.platform.fabric.config import ActuatorConfig, load_config
from mantagrid.platform.surface import SurfaceConfig, SurfacePlatform
from mantagrid.runtime.parallel import run_parallel
from mantagrid.runtime.reach import ReachTask, run_reach
from mantagrid.runtime.reach_config import ReachConfig
from mantagrid.runtime.tuning import tuned_reach_config

FABRIC_ROWS = Path("docs/results/surface-validation-fitted/rows")
FABRIC_PREFIX = "fabric-cfg-0cb9150f37"
"""The draped fabric's validation rows (``--fabric-config fabric-draped-fitted.yaml``)."""
DRAPED_FITTED = Path("src/mantagrid/data/fabric-draped-fitted.yaml")


def parse_variant(text: str) -> tuple[str, float | None, float]:
    """(label, speed limit or None, blend seconds) of ``none``, ``speed=V``, ``blend=S`` or
    both joined by ``+`` (``speed=0.15+blend=0.3``)."""
    if text == "none":
        return "neither (unlimited)", None, 0.0
    speed: float | None = None
    blend = 0.0
    labels: list[str] = []
    seen: set[str] = set()
    for part in text.split("+"):
        kind, _, value = part.partition("=")
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if kind in seen:
            number = math.nan  # each at most once
        seen.add(kind)
        if kind == "speed" and number > 0.0:
            speed = number
            labels.append(f"speed {1000 * number:.0f} mm/s")
        elif kind == "blend" and number >= 0.0:
            blend = number
            labels.append(f"blend {number:.1f} s")
        else:
            raise SystemExit(
                f"bad variant {text!r}: none, speed=V, blend=S or speed=V+blend=S (V > 0, S >= 0)"
            )
    return " + ".join(labels), speed, blend


class Variant:
    def __init__(self, text: str, backend: str, fabric_config: Path) -> None:
        self.label, self.speed, self.blend = parse_variant(text)
        self.backend = backend
        self.fabric_config = fabric_config

    def platform(self, grid: str) -> Platform:
        layout = Layout.from_grid(grid)
        if self.backend == "surface":
            return SurfacePlatform(layout, SurfaceConfig(actuator_max_speed_m_s=self.speed))
        config = load_config(self.fabric_config)
        actuator = ActuatorConfig(**{**config.actuator.to_dict(), "max_speed_m_s": self.speed})
        return FabricPlatform(layout, config.model_copy(update={"actuator": actuator}))

    def reach_config(self, platform: Platform, **overrides: Any) -> ReachConfig:
        sheet = str(getattr(platform, "sheet", "draped"))
        return tuned_reach_config(sheet, closed_loop={"handover_blend_s": self.blend}, **overrides)


def multi_object(variant: Variant, cases: list[str], seeds: int | None) -> list[str]:
    rows = []
    for case in cases:
        grid, tasks = case_tasks(case)
        runs = all_ok = delivered = objects = 0
        failures: Counter[str] = Counter()
        for seed in range(seeds if seeds is not None else SEEDS.get(case, 1)):
            platform = variant.platform(grid)
            config = variant.reach_config(platform, mode="closed-loop", timeout_s=150.0)
            result = run_parallel(platform, tasks, config, seed=seed)
            platform.close()
            reached = sum(r.success for r in result.results.values())
            failures.update(r.outcome for r in result.results.values() if not r.success)
            runs += 1
            all_ok += reached == len(tasks)
            delivered += reached
            objects += len(tasks)
        text = ", ".join(f"{k} {v}" for k, v in sorted(failures.items())) or "—"
        rows.append(
            f"| {variant.label} | {case} | {delivered} / {objects} | {all_ok} / {runs} | {text} |"
        )
        print(rows[-1], flush=True)
    return rows


def suite(variant: Variant, count: int) -> str:
    """The first ``count`` reach-suite tasks: tasks reached, and the failures' outcomes."""
    trials = get_experiment("reach-suite").trials(ExperimentOptions(backend=variant.backend))
    reached = 0
    failures: Counter[str] = Counter()
    for trial in trials[:count]:
        p = trial.params
        platform = variant.platform(p["grid"])
        timeout = TIMEOUT_BASE_S + TIMEOUT_PER_HOP_S * int(p["hops"])
        config = variant.reach_config(platform, mode=p["mode"], timeout_s=timeout)
        task = ReachTask(resolve_object(p["object_spec"]), tuple(p["start"]), tuple(p["target"]))
        result = run_reach(platform, task, config, seed=trial.seed)
        platform.close()
        reached += result.success
        if not result.success:
            failures[result.outcome] += 1
    text = ", ".join(f"{k} {v}" for k, v in sorted(failures.items())) or "—"
    line = f"| {variant.label} | {reached} / {min(count, len(trials))} | {text} |"
    print(line, flush=True)
    return line


def passing(variant: Variant, modes: list[str]) -> str:
    layout = Layout.from_grid("2x2")
    agree, total, differ = 0, 0, []
    for mode in modes:
        for dst in PASS_DESTINATIONS:
            for name in OBJECTS:
                row = FABRIC_ROWS / f"{FABRIC_PREFIX}-pass-{mode}-M0-M{dst}-{name}.json"
                fabric = json.loads(row.read_text())["final_module"]
                platform = variant.platform("2x2")
                config = variant.reach_config(platform, mode=mode)
                task = ReachTask(
                    get_object(name), layout.module_center(0), layout.module_center(dst)
                )
                result = run_reach(platform, task, config)
                platform.close()
                end = None if result.outcome == "lost" else result.modules_visited[-1]
                surface = "off" if end is None else f"M{end}"
                total += 1
                if surface == fabric:
                    agree += 1
                else:
                    differ.append(f"{mode} M0->M{dst} {name} (fabric {fabric}, here {surface})")
    line = f"| {variant.label} | {agree} / {total} | {'; '.join(differ) or '—'} |"
    print(line, flush=True)
    return line


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--variants", default="none,speed=0.15,speed=0.3,blend=0.3,blend=0.6")
    parser.add_argument("--backend", default="surface", choices=("surface", "fabric"))
    parser.add_argument("--fabric-config", type=Path, default=DRAPED_FITTED)
    parser.add_argument("--cases", default=",".join(CASES))
    parser.add_argument(
        "--seeds", type=int, default=None, help="seeds per case (default: the experiment's)"
    )
    parser.add_argument("--suite", type=int, default=0, help="also the first N reach-suite tasks")
    parser.add_argument("--passing", action="store_true", help="also the validation's passes")
    parser.add_argument(
        "--pass-modes", default=",".join(PASS_MODES), help="the passes' modes (comma-separated)"
    )
    parser.add_argument("--out", type=Path, default=Path("docs/results/handover"))
    args = parser.parse_args()
    variants = [Variant(v, args.backend, args.fabric_config) for v in args.variants.split(",")]
    cases = [c for c in args.cases.split(",") if c]
    t0 = time.perf_counter()
    mo_rows: list[str] = []
    pass_rows: list[str] = []
    suite_rows: list[str] = []
    for variant in variants:
        mo_rows += multi_object(variant, cases, args.seeds)
        if args.suite:
            suite_rows.append(suite(variant, args.suite))
        if args.passing:
            pass_rows.append(passing(variant, args.pass_modes.split(",")))
    given = sys.argv[1:]
    kept = [
        a
        for i, a in enumerate(given)
        if not (a.startswith("--out") or given[i - 1 : i] == ["--out"])
    ]
    command = "python scripts/handover_study.py " + " ".join(kept)
    where = (
        "the draped sheet's surface"
        if args.backend == "surface"
        else f"the fabric of `{args.fabric_config}`"
    )
    lines = [
        f"# Hand-over throws: the variants on {where}",
        "",
        f"Made by `{command.strip()}` (the draped control tuning).",
        "",
    ]
    if mo_rows:
        lines += [
            "## Multi-object (closed loop): objects within 0.03 m",
            "",
            "| variant | case | objects | runs with all | failures |",
            "|---|---|---|---|---|",
            *mo_rows,
        ]
    if suite_rows:
        lines += [
            "",
            f"## The reach suite's first {args.suite} tasks",
            "",
            "| variant | reached | failures |",
            "|---|---|---|",
            *suite_rows,
        ]
    if pass_rows:
        lines += [
            "",
            "## Passing: the module each object ends in, against the draped fabric's stored "
            f"rows ({args.pass_modes})",
            "",
            "| variant | agree | disagreements |",
            "|---|---|---|",
            *pass_rows,
        ]
    lines += ["", f"Wall time: {time.perf_counter() - t0:.0f} s."]
    args.out.mkdir(parents=True, exist_ok=True)
    name = "summary.md" if args.backend == "surface" else "fabric.md"
    text = "\n".join(lines) + "\n"
    while "\n\n\n" in text:
        text = text.replace("\n\n\n", "\n\n")
    (args.out / name).write_text(text)


if __name__ == "__main__":
    main()
