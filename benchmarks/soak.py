"""A soak: N consecutive reach tasks on the emulated hardware with faults injected at random.

Nine firmware-in-the-loop boards (A0-A8, the real firmware on the host), the Motive
emulator and the kinematic world (:mod:`mantagrid.testing.rig`), the hardware backend, and
per task a run folder. Faults, about ``--fault-rate`` of the tasks, all seven kinds in
shuffled rounds: a board unplugged mid-task and plugged back at the same URL, a stall, a
lost encoder, damaged serial frames, a mocap dropout of 0.1-2 s, a rigid body lost for
0.1-2.5 s, and a SIGTERM to the worker process, which a new worker resumes from. A
supervisor process runs the worker with a per-task watchdog (a hang is counted, the worker
killed and restarted). At the end every run folder is checked (final status, every
trajectory part readable, summary.json consistent, one row per control period) and the
figures printed and written as ``soak.json`` and ``soak.md`` in ``--out``. Usage::

    python benchmarks/soak.py [--tasks 1000] [--seed 0] [--fault-rate 0.3] [--out soak-out]

Real time (``platform.pace`` true, 0.1 s per control period): about 2-3 s per task. Needs
a C++ compiler (the emulator is built on first use) and pyserial. See
``docs/hardware/platform.md`` (the soak) and ``mantagrid.testing.soak``.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from mantagrid.testing.firmware import build_emulator
from mantagrid.testing.soak import SoakConfig, run_soak


def _say(line: str) -> None:
    print(f"[{time.strftime('%H:%M:%S')}] {line}", flush=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tasks", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--fault-rate", type=float, default=0.3)
    parser.add_argument("--out", type=Path, default=Path("soak-out"))
    parser.add_argument("--progress-every", type=int, default=25, help="tasks between lines")
    args = parser.parse_args()
    if args.tasks < 1 or not 0.0 <= args.fault_rate <= 1.0:
        print("error: --tasks must be >= 1 and --fault-rate in [0, 1]", file=sys.stderr)
        return 2
    if args.out.exists() and any(args.out.iterdir()):
        print(f"error: {args.out} is not empty: give a new --out folder", file=sys.stderr)
        return 2
    build_emulator()  # once, before the workers start
    _say(f"soak: {args.tasks} tasks, seed {args.seed}, fault rate {args.fault_rate} -> {args.out}")
    figures = run_soak(
        SoakConfig(
            tasks=args.tasks,
            seed=args.seed,
            fault_rate=args.fault_rate,
            out=args.out,
            progress=_say,
            progress_every=args.progress_every,
        )
    )
    print((args.out / "soak.md").read_text())
    print(json.dumps({k: figures[k] for k in ("tasks_finished", "rows_lost", "hangs")}))
    bad = figures["hangs"] or figures["rows_lost"] or figures["unexpected_outcomes"]
    incomplete = figures["run_folders"] - figures["run_folders_complete"]
    return 1 if bad or incomplete else 0


if __name__ == "__main__":
    sys.exit(main())
