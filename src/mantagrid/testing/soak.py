"""A soak: many reach tasks on the emulated hardware with faults injected, nothing lost.

Two processes. The **supervisor** (:func:`run_soak`) writes the plan
(:mod:`.soak_plan`) into the output folder, starts a **worker**
(``python -m mantagrid.testing.soak worker --out DIR``), reads the worker's progress (one
JSON object per line on its stdout), and

- keeps a per-task watchdog: a task that has not ended ``timeout_s + WATCHDOG_SLACK_S``
  after it started is a **hang**: the worker is killed, the task recorded as ``hang`` and a
  new worker started;
- sends SIGTERM to the worker during the tasks the plan says (the ``sigterm`` fault),
  expects it to exit with status 143 (128 + SIGTERM), and starts a new worker, which
  resumes at the first unfinished task;
- at the end checks every run folder (:func:`check_run_folder`) and writes the figures
  (:func:`summarise`) as ``soak.json`` and ``soak.md``.

The worker (:func:`run_worker`) opens a rig (:func:`~.rig.open_rig`: nine boards, the
Motive emulator, the kinematic world) and one :class:`HardwarePlatform` on it, and runs
the unfinished tasks of the plan in order, each into its own run folder
(``runs/task-NNNNN-aA``, attempt ``A``), through :func:`run_task`: the task's fault is
injected by a recorder at the planned control period (:class:`FaultInjector`) or, for a
stall and a lost encoder, by plugging in a faulty board before the task (both are options
of the emulator at its start). After each task it appends the task's record to
``ledger.jsonl`` (flushed and synced: a task is either in the ledger or run again) with its
memory (``VmRSS``) and open file descriptors.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import selectors
import signal
import subprocess
import sys
import time
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import IO, Any

from mantagrid.errors import MantagridError
from mantagrid.events import Event
from mantagrid.interrupts import Interrupted, stop_on_signals
from mantagrid.platform.base import PlacedObject
from mantagrid.platform.hardware.platform import HardwarePlatform
from mantagrid.recording import RunFolder, RunRecorder, StepRecord
from mantagrid.runtime.reach import ReachConfig, ReachResult, ReachTask, run_reach
from mantagrid.testing.firmware import build_emulator
from mantagrid.testing.rig import SPHERE, START_M, Rig, lean_wire, open_rig
from mantagrid.testing.soak_plan import (
    STALE_WAIT_S,
    STALL_ABOVE_M,
    Fault,
    TaskPlan,
    documented_outcomes,
    plan_soak,
)
from mantagrid.testing.soak_report import check_run_folder, soak_markdown, summarise

PLAN_FILE = "plan.json"
LEDGER_FILE = "ledger.jsonl"
RUNS_DIR = "runs"
WORKER_LOG = "worker.log"
WATCHDOG_SLACK_S = 30.0
"""A task may take this much longer than its timeout (reset, fault delays) before it is a hang."""
STARTUP_S = 60.0
"""A worker must have its rig up (and every later silence must end) within this."""
SIGTERM_GRACE_S = 20.0
"""A worker told to stop must exit within this (else it is a hang)."""
MAX_RESTARTS = 50


# ---------------------------------------------------------------------- the process
def process_sample() -> dict[str, int]:
    """This process' resident memory (kB, ``/proc/self/status``) and open descriptors."""
    rss_kb = 0
    with open("/proc/self/status", encoding="ascii") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                rss_kb = int(line.split()[1])
    return {"rss_kb": rss_kb, "fds": len(os.listdir("/proc/self/fd"))}


def _emit(stream: IO[str], **message: Any) -> None:
    stream.write(json.dumps(message) + "\n")
    stream.flush()


def _append_line(path: Path, record: Mapping[str, Any]) -> None:
    with path.open("a", encoding="utf-8") as ledger:
        ledger.write(json.dumps(record) + "\n")
        ledger.flush()
        os.fsync(ledger.fileno())


def read_ledger(out: Path) -> list[dict[str, Any]]:
    """Every record of ``ledger.jsonl`` (a torn last line is ignored)."""
    path = out / LEDGER_FILE
    if not path.exists():
        return []
    records = []
    for line in path.read_text(encoding="utf-8").splitlines():
        with contextlib.suppress(json.JSONDecodeError):
            records.append(json.loads(line))
    return records


def read_plan(out: Path) -> list[TaskPlan]:
    data = json.loads((out / PLAN_FILE).read_text(encoding="utf-8"))
    return [TaskPlan.from_dict(item) for item in data["tasks"]]


# ---------------------------------------------------------------------- one task
class FaultInjector:
    """A loop recorder that injects a task's fault at its control period, and undoes it.

    :meth:`before` runs before the task (a stall or a lost encoder: a faulty board is
    plugged in at the same URL), :meth:`after` after it, whatever happened (the board
    plugged back, the gate opened, the rigid body shown). ``injected`` says whether the
    fault happened at all (a task can end before its planned period).
    """

    def __init__(self, rig: Rig, platform: HardwarePlatform, fault: Fault | None) -> None:
        self.rig = rig
        self.platform = platform
        self.fault = fault
        self.steps = 0
        self.injected = False
        self.events: Counter[str] = Counter()
        self._until: float | None = None
        self._swapped: str | None = None
        self._swapped_at = 0.0
        self._unplugged: str | None = None

    def before(self) -> None:
        fault = self.fault
        if fault is None or fault.kind not in ("stall", "lost_encoder"):
            return
        assert fault.board is not None
        self._swap(fault.board, fault)
        self._swapped_at = time.monotonic()
        self.injected = True

    def _swap(self, board_id: str, fault: Fault | None) -> None:
        """Plug a new board (faulty or healthy) in place of ``board_id``, at its URL."""
        bus = self.platform.bus
        if bus is not None:
            # the host sees the port go away (a pulled USB device): the next reset
            # reconnects and re-homes the board
            bus.connections[board_id].close()
        stall = START_M + STALL_ABOVE_M if fault is not None and fault.kind == "stall" else None
        lost = fault.delay_s if fault is not None and fault.kind == "lost_encoder" else None
        self.rig.replug(board_id, stall=stall, lost_encoder_after_s=lost)
        self._swapped = board_id if fault is not None else None

    def record_step(self, step: StepRecord) -> None:
        self.steps += 1
        self.events.update(e.kind for e in step.observation.events)
        fault = self.fault
        if fault is None:
            return
        if self._until is not None and time.monotonic() >= self._until:
            self._restore()
        if self.injected or self.steps != fault.step:
            return
        if fault.kind == "unplug":
            assert fault.board is not None
            self.rig.unplug(fault.board)
            self._unplugged = fault.board
        elif fault.kind == "frames":
            assert fault.board is not None
            url = self.rig.url(fault.board)
            self.rig.wire.damage_next_writes(url, {1: "corrupt", 3: "truncate"})
            self.rig.wire.damage_reads[self.rig.url(_other(fault.board))] = [1]
        elif fault.kind == "mocap_dropout":
            assert self.rig.gate is not None
            self.rig.gate.close()
            self._until = time.monotonic() + fault.duration_s
        elif fault.kind == "rigid_body_lost":
            self.rig.world.hide(SPHERE.name)
            self._until = time.monotonic() + fault.duration_s
        else:
            return
        self.injected = True

    def record_event(self, event: Event, source: str | None) -> None:
        return None

    def _restore(self) -> None:
        self._until = None
        if self.rig.gate is not None:
            self.rig.gate.open()
        self.rig.world.show(SPHERE.name)

    def after(self) -> None:
        """Undo the fault: open the gate, show the body, plug the board back in.

        A lost encoder counts as injected only if the task lasted until the encoder went, an
        unplugged board only if the platform missed it before the task ended.
        """
        fault = self.fault
        if fault is not None and fault.kind == "lost_encoder" and self.injected:
            self.injected = time.monotonic() >= self._swapped_at + fault.delay_s
        self._restore()
        for url in list(self.rig.wire.damage_writes):
            self.rig.wire.damage_writes.pop(url)
        self.rig.wire.damage_reads.clear()
        if self._unplugged is not None:
            bus = self.platform.bus
            conn = None if bus is None else bus.connections[self._unplugged]
            if conn is not None and conn.connected:
                # the task ended in the period the board was pulled: the platform never
                # missed it, so the fault did not happen during the task; close the
                # host's end as for a swap, so that the next reset reconnects it
                self.injected = False
                conn.close()
            self.rig.replug(self._unplugged)
            self._unplugged = None
        if self._swapped is not None:
            self._swap(self._swapped, None)


def _other(board_id: str) -> str:
    return f"A{(int(board_id[1:]) + 4) % 9}"


def reach_config(plan: TaskPlan) -> ReachConfig:
    """The executor's settings for a soak task (timed passes, short settle)."""
    return ReachConfig(
        mode="timed",
        timeout_s=plan.timeout_s,
        stale_wait_s=STALE_WAIT_S,
        success={"settle_time_s": 0.3},
    )


def _fault_outcome(log: Sequence[Event]) -> str | None:
    """The kind of the last fault that stopped a call (the platform logs it with ``where``)."""
    stops = [e.kind for e in log if "where" in e.data]
    return stops[-1] if stops else None


def run_task(
    rig: Rig, platform: HardwarePlatform, plan: TaskPlan, runs: Path, attempt: int = 0
) -> dict[str, Any]:
    """Run one planned task into a new run folder; its record (see :func:`run_worker`).

    An :class:`~mantagrid.interrupts.Interrupted` is re-raised after the folder got its
    summary (the folder marks itself interrupted).
    """
    name = f"task-{plan.index:05d}-a{attempt}"
    config = {"soak_task": plan.to_dict(), "attempt": attempt, "platform": platform.describe()}
    folder = RunFolder(runs / name, config=config, seed=plan.index)
    injector = FaultInjector(rig, platform, plan.fault)
    logged = len(platform.fault_log)
    started = time.monotonic()
    result: ReachResult | None = None
    error: str | None = None
    outcome: str
    reset = [False]  # the task's reset was called: the platform counts its periods
    record: dict[str, Any] = {"task": plan.index, "attempt": attempt, "run_dir": str(folder.path)}

    def summary(outcome: str) -> dict[str, Any]:
        faults = platform.fault_log[logged:]
        events = injector.events + Counter(e.kind for e in faults)
        return {
            **record,
            "outcome": outcome,
            "kind": plan.kind,
            "fault": None if plan.fault is None else plan.fault.kind,
            "injected": injector.injected,
            "expected": sorted(documented_outcomes(plan.fault if injector.injected else None)),
            "events": dict(sorted(events.items())),
            "periods": round(platform.time_s / platform.control_period_s) if reset[0] else 0,
            "rows_recorded": injector.steps,
            "error": error,
            "result": None if result is None else result.to_dict(),
            "wall_s": round(time.monotonic() - started, 3),
        }

    with folder:
        try:
            injector.before()
            scene = rig.place(PlacedObject(SPHERE, *plan.start))
            reset[0] = True
            # level the surface the last task left tilted, then put the object down on it
            # (a person places it on a level sheet; on a tilted one it would slide away)
            platform.reset(scene)
            rig.place(PlacedObject(SPHERE, *plan.start))
            result = run_reach(
                platform,
                ReachTask(SPHERE, plan.start, plan.target),
                reach_config(plan),
                seed=plan.index,
                recorders=[RunRecorder(folder), injector],
            )
            outcome = result.outcome
        except KeyboardInterrupt:
            injector.after()
            folder.write_summary(summary("interrupted"))
            raise
        except Exception as exc:  # a fault that stopped the task: its outcome is the kind
            error = f"{type(exc).__name__}: {exc}"
            outcome = _fault_outcome(platform.fault_log[logged:]) or f"error:{type(exc).__name__}"
        injector.after()
        done = summary(outcome)
        folder.write_summary(done)
        if error is not None:
            folder.fail(error)
    return done


# ---------------------------------------------------------------------- the worker
def run_worker(out: Path, stdout: IO[str] = sys.stdout) -> int:
    """Run the plan's unfinished tasks (see the module docstring); the exit status."""
    plan = read_plan(out)
    runs = out / RUNS_DIR
    runs.mkdir(exist_ok=True)
    ledger = read_ledger(out)
    finished = {r["task"] for r in ledger if r.get("finished")}
    attempts = Counter(r["task"] for r in ledger)
    life = os.getpid()
    with stop_on_signals(), contextlib.ExitStack() as stack:
        emulator = build_emulator()
        rig = stack.enter_context(
            open_rig(out / "rig" / str(life), emulator, stable_ports=True, wire=lean_wire())
        )
        platform = rig.platform()
        stack.callback(platform.close)
        _emit(stdout, event="ready", pid=life, **process_sample())
        for task in plan:
            if task.index in finished:
                continue
            attempt = attempts[task.index]
            _emit(stdout, event="start", task=task.index, attempt=attempt)
            try:
                record = run_task(rig, platform, task, runs, attempt)
            except Interrupted as exc:
                _append_line(
                    out / LEDGER_FILE,
                    {
                        "task": task.index,
                        "attempt": attempt,
                        "finished": False,
                        "outcome": "interrupted",
                        "signal": exc.signum,
                        "worker": life,
                        **process_sample(),
                    },
                )
                raise
            record.update(finished=True, worker=life, **process_sample())
            _append_line(out / LEDGER_FILE, record)
            _emit(stdout, event="done", **record)
    _emit(stdout, event="finished")
    return 0


# ---------------------------------------------------------------------- run folders
@dataclass
class SoakConfig:
    tasks: int = 1000
    seed: int = 0
    fault_rate: float = 0.3
    out: Path = Path("soak-out")
    python: str = sys.executable
    progress: Callable[[str], None] | None = None
    progress_every: int = 25
    watchdog_slack_s: float = WATCHDOG_SLACK_S


@dataclass
class _Lives:
    """What the supervisor saw of its workers."""

    restarts: int = 0
    hangs: list[dict[str, Any]] = field(default_factory=list)
    sigterms: list[dict[str, Any]] = field(default_factory=list)
    exits: list[int] = field(default_factory=list)
    samples: list[dict[str, Any]] = field(default_factory=list)


def run_soak(config: SoakConfig) -> dict[str, Any]:
    """Plan, supervise the workers to the end, check the folders; the figures."""
    out = config.out
    out.mkdir(parents=True, exist_ok=True)
    plans = plan_soak(config.tasks, config.seed, config.fault_rate)
    plan_doc = {"seed": config.seed, "fault_rate": config.fault_rate}
    (out / PLAN_FILE).write_text(
        json.dumps({**plan_doc, "tasks": [p.to_dict() for p in plans]}, indent=1)
    )
    by_index = {p.index: p for p in plans}
    lives = _Lives()
    started = time.monotonic()
    say = config.progress or (lambda line: None)
    while True:
        ledger = read_ledger(out)
        if {r["task"] for r in ledger if r.get("finished")} >= set(by_index):
            break
        if lives.restarts > MAX_RESTARTS:
            say(f"giving up after {lives.restarts} worker restarts")
            break
        rc = _supervise_one(config, by_index, lives, started, say)
        lives.exits.append(rc)
        lives.restarts += 1
    wall_s = time.monotonic() - started
    checks = [check_run_folder(p) for p in sorted((out / RUNS_DIR).glob("task-*"))]
    figures = summarise(config, plans, read_ledger(out), checks, lives, wall_s)
    (out / "soak.json").write_text(json.dumps(figures, indent=2) + "\n")
    (out / "soak.md").write_text(soak_markdown(figures))
    return figures


@dataclass
class _Watch:
    """One worker as its supervisor sees it: the task it runs, when it counts as hung, and
    the SIGTERM a planned fault sends it."""

    config: SoakConfig
    plans: Mapping[int, TaskPlan]
    deadline: float
    current: tuple[int, int] | None = None
    term_at: float | None = None
    termed: dict[str, Any] | None = None

    def signal_due(self, worker: subprocess.Popen[bytes], now: float) -> None:
        """Send the planned SIGTERM once its time has come."""
        if self.term_at is not None and now >= self.term_at and self.termed is not None:
            worker.send_signal(signal.SIGTERM)
            self.termed["sent"] = True
            self.term_at = None
            self.deadline = now + SIGTERM_GRACE_S

    def wait_s(self, now: float) -> float:
        end = self.deadline if self.term_at is None else min(self.deadline, self.term_at)
        return end - now

    def hang(self) -> dict[str, Any]:
        return {
            "task": self.current[0] if self.current else None,
            "during": "task" if self.current else "start",
            "sigterm": self.termed is not None,
        }

    def heard(self, message: dict[str, Any], now: float) -> bool:
        """Follow one progress message; whether it reports a finished task."""
        event = message.get("event")
        if event == "ready":
            self.deadline = now + STARTUP_S
        elif event == "start":
            self.current = (int(message["task"]), int(message["attempt"]))
            plan = self.plans[self.current[0]]
            self.deadline = now + plan.timeout_s + self.config.watchdog_slack_s
            fault = plan.fault
            if fault is not None and fault.kind == "sigterm" and self.current[1] == 0:
                self.term_at = now + fault.delay_s
                self.termed = {"task": self.current[0], "sent": False}
        elif event == "done":
            if self.termed is not None and not self.termed["sent"]:
                self.term_at, self.termed = None, None  # the task ended before its signal
            self.current = None
            self.deadline = now + STARTUP_S
            return True
        return False


def _supervise_one(
    config: SoakConfig,
    plans: Mapping[int, TaskPlan],
    lives: _Lives,
    started: float,
    say: Callable[[str], None],
) -> int:
    """Run one worker to its exit (or kill it at a hang); its exit status."""
    out = config.out
    command = [config.python, "-m", "mantagrid.testing.soak", "worker", "--out", str(out)]
    with (out / WORKER_LOG).open("ab") as log:
        worker = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=log)
    assert worker.stdout is not None
    selector = selectors.DefaultSelector()
    selector.register(worker.stdout, selectors.EVENT_READ)
    watch = _Watch(config, plans, time.monotonic() + STARTUP_S)
    buffer = b""
    eof = False
    try:
        while not eof:
            watch.signal_due(worker, time.monotonic())
            wait = watch.wait_s(time.monotonic())
            if wait <= 0:
                _kill_hung(worker, watch, lives, out, say)
                break
            if not selector.select(wait):
                continue
            chunk = os.read(worker.stdout.fileno(), 65536)
            eof = not chunk
            buffer += chunk
            *lines, buffer = buffer.split(b"\n")
            for line in lines:
                try:
                    message = json.loads(line)
                except json.JSONDecodeError:
                    say(f"worker: {line.decode(errors='replace')}")  # not a progress line
                    continue
                if message.get("event") in ("ready", "done"):
                    lives.samples.append({"at": message["event"], **message})
                if watch.heard(message, time.monotonic()):
                    _progress(message, plans, lives, started, config, say)
    finally:
        selector.close()
        worker.stdout.close()
        try:
            rc = worker.wait(timeout=SIGTERM_GRACE_S)
        except subprocess.TimeoutExpired:
            worker.kill()
            rc = worker.wait()
    termed = watch.termed
    if termed is not None and termed["sent"]:
        termed["exit_status"] = rc
        lives.sigterms.append(termed)
        say(f"task {termed['task']}: SIGTERM sent, worker exited {rc}; restarting")
    elif rc != 0:
        say(f"worker exited {rc}; restarting")
    return rc


def _kill_hung(
    worker: subprocess.Popen[bytes],
    watch: _Watch,
    lives: _Lives,
    out: Path,
    say: Callable[[str], None],
) -> None:
    """A worker past its deadline: recorded, killed, its task's attempt ledgered as hung."""
    hang = watch.hang()
    lives.hangs.append(hang)
    say(f"HANG: {hang}; killing the worker")
    worker.kill()
    if watch.current is not None:
        task, attempt = watch.current
        _append_line(
            out / LEDGER_FILE,
            {"task": task, "attempt": attempt, "finished": True, "outcome": "hang"},
        )


def _progress(
    message: Mapping[str, Any],
    plans: Mapping[int, TaskPlan],
    lives: _Lives,
    started: float,
    config: SoakConfig,
    say: Callable[[str], None],
) -> None:
    done = sum(1 for s in lives.samples if s["at"] == "done")
    fault = message.get("fault")
    odd = message["outcome"] not in message["expected"]
    if fault or odd or done % config.progress_every == 0:
        elapsed = time.monotonic() - started
        note = "" if message["injected"] else ", not injected"
        if fault == "sigterm":
            note = f", attempt {message['attempt']}"
        say(
            f"task {message['task'] + 1}/{len(plans)} {message['outcome']}"
            + (f" (fault {fault}{note})" if fault else "")
            + (" UNEXPECTED" if odd else "")
            + f"  [{done} done, {elapsed / 60:.1f} min, rss {message['rss_kb'] / 1024:.0f} MiB,"
            f" {message['fds']} fds]"
        )


# ---------------------------------------------------------------------- the figures
def main(argv: Sequence[str] | None = None) -> int:
    """``python -m mantagrid.testing.soak worker --out DIR`` (the supervisor starts it)."""
    parser = argparse.ArgumentParser(prog="python -m mantagrid.testing.soak")
    commands = parser.add_subparsers(dest="command", required=True)
    worker = commands.add_parser("worker", help="run the unfinished tasks of DIR/plan.json")
    worker.add_argument("--out", type=Path, required=True)
    args = parser.parse_args(argv)
    try:
        return run_worker(args.out)
    except Interrupted as exc:
        return 128 + exc.signum
    except MantagridError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
