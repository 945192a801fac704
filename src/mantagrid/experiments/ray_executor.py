"""Trials as Ray tasks: the ``--executor ray`` of the experiment runner.

The only module of mantagrid that imports Ray, and only when an executor is asked to run a
trial. Each trial is one task (``ray.remote``, one CPU) that runs the same trial function
as the local executor and returns the row :func:`~mantagrid.experiments.rows.complete_row`
made; this process (the driver) stores it under ``out_dir/rows`` with the same
:func:`~mantagrid.experiments.rows.store_row`, so rows are written in one place whatever
the cluster's file systems. The task runs in the driver's working directory when that
exists on its node (always on a local instance, on a cluster where it is shared), so the
run folders go where the local executor puts them and relative paths (``--out``,
``--fabric-config``) mean the same.

Where Ray runs:

- address None or ``local``: a local Ray instance started for the run, with ``jobs`` CPUs,
  its ports on 127.0.0.1 only (``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``, Ray's single-machine
  mode), no dashboard, usage statistics off unless ``RAY_USAGE_STATS_ENABLED`` says
  otherwise; shut down when the executor closes;
- ``auto``, ``HOST:PORT``, ``ray://HOST:PORT``: a running cluster (``ray.init(address)``);
  closing disconnects and leaves the cluster running;
- Ray already initialised in this process (a test, a notebook): that connection, left open.

At most ``jobs`` trials are in flight at once: the others wait in this process, so an
interrupted sweep has little to cancel. On ``KeyboardInterrupt`` (Ctrl-C, SIGTERM, SIGHUP)
the executor cancels the queued tasks and the running ones (Ray raises
``KeyboardInterrupt`` in them: the trial ends as interrupted and closes its run folder),
waits for them at most :data:`~mantagrid.experiments.executors.WORKER_STOP_TIMEOUT_S`, then
force-cancels what is left; a row is stored only for a task that had finished.
"""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import threading
import time
from collections import deque
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import Any

from mantagrid.errors import ClusterError
from mantagrid.experiments.executors import LOCAL_ADDRESS, WORKER_STOP_TIMEOUT_S, RowDone
from mantagrid.experiments.rows import TrialFunction, complete_row, store_row
from mantagrid.experiments.trials import Trial
from mantagrid.interrupts import STOP_SIGNALS, stop_on_signals

WAIT_S = 0.25
"""The driver's wait for a finished task, between checks for a stop signal."""
PROBE_TIMEOUT_S = 5.0
"""How long a cluster's ``HOST:PORT`` may take to accept a connection before Ray is asked
(Ray itself retries an address where nothing answers for minutes)."""


def _probe(address: str) -> None:
    """A :class:`ClusterError` at once when nothing accepts connections at ``address``
    (``HOST:PORT`` or ``ray://HOST:PORT``; ``auto`` is left to Ray)."""
    hostport = address.removeprefix("ray://")
    host, sep, port = hostport.rpartition(":")
    if not sep or not port.isdigit():
        return
    try:
        socket.create_connection((host.strip("[]"), int(port)), PROBE_TIMEOUT_S).close()
    except OSError as err:
        reason = err.strerror or type(err).__name__
        raise ClusterError(
            f"--address {address}: nothing accepts connections there ({reason}); "
            "is the Ray head running (ray start --head) and the port open?"
        ) from None


def _ray_trial(fn: TrialFunction, trial: Trial, runs_dir: Path, cwd: str) -> dict[str, Any]:
    """The Ray task: the trial's row (its run folders under ``runs_dir``), in the driver's
    working directory ``cwd`` when this node has it. SIGINT (how ``ray.cancel`` stops a
    running task), SIGTERM and SIGHUP end the trial as interrupted. Ray starts its workers
    with SIGINT blocked; a stop that arrives inside a control period is raised again as a
    real signal when the period ends (:func:`mantagrid.interrupts.deferred`), so the trial
    unblocks them while it runs, or that stop would never come."""
    if cwd and os.path.isdir(cwd):
        os.chdir(cwd)
    stops = (*STOP_SIGNALS, signal.SIGINT)
    mask = signal.pthread_sigmask(signal.SIG_UNBLOCK, stops)
    try:
        with stop_on_signals(stops):
            return complete_row(fn, trial, runs_dir)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, mask)


@contextlib.contextmanager
def _keep_signal_handlers(shield_children: bool) -> Iterator[None]:
    """``ray.init`` replaces the driver's SIGTERM handler: put this process's back. With
    ``shield_children`` (a local instance) the stop signals are blocked while Ray starts its
    processes, which inherit the mask: a SIGTERM or SIGHUP sent to the whole process group
    (GNU ``timeout``, a closed terminal) then stops this driver, which cancels its trials,
    instead of killing the local instance under it; Ray blocks SIGINT in them the same way."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    saved = {sig: signal.getsignal(sig) for sig in (*STOP_SIGNALS, signal.SIGINT)}
    blocked = set(STOP_SIGNALS) if shield_children else set()
    previous_mask = signal.pthread_sigmask(signal.SIG_BLOCK, blocked) if blocked else None
    try:
        yield
    finally:
        for sig, handler in saved.items():
            if handler is not None:
                signal.signal(sig, handler)
        if previous_mask is not None:  # a signal that came meanwhile is delivered now
            signal.pthread_sigmask(signal.SIG_SETMASK, previous_mask)


class RayExecutor:
    """Trials as Ray tasks, at most ``jobs`` in flight (see the module's description)."""

    def __init__(self, jobs: int = 1, address: str | None = None) -> None:
        self.jobs = max(1, int(jobs))
        self.address = address
        self._ray: Any = None
        self._task: Any = None
        self._owns_connection = False

    @property
    def starts_local_instance(self) -> bool:
        return self.address in (None, LOCAL_ADDRESS)

    def connect(self) -> Any:
        """Start the local instance or join the cluster (once); the ``ray`` module. Running
        a trial does it; a benchmark calls it to time the start apart."""
        if self._ray is not None:
            return self._ray
        if self.address is not None and not self.starts_local_instance:
            _probe(self.address)
        if self.starts_local_instance:
            # Ray's single-machine mode: every port on 127.0.0.1 (set before ray imports)
            os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
            os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
        import ray

        if not ray.is_initialized():
            with _keep_signal_handlers(self.starts_local_instance):
                try:
                    if self.starts_local_instance:
                        ray.init(
                            num_cpus=self.jobs,
                            include_dashboard=False,
                            _node_ip_address="127.0.0.1",
                        )
                    else:
                        ray.init(address=self.address)
                except (ConnectionError, RuntimeError, ValueError) as err:
                    where = self.address or "a local instance"
                    first = str(err).strip().splitlines()[0] if str(err).strip() else ""
                    raise ClusterError(
                        f"--address {where}: cannot start or join Ray: {first}"
                    ) from None
            self._owns_connection = True
        self._ray = ray
        self._task = ray.remote(num_cpus=1)(_ray_trial)
        return ray

    def run(self, todo: Sequence[Trial], fn: TrialFunction, out_dir: Path, done: RowDone) -> None:
        if not todo:
            return  # nothing to send: Ray is not even started
        ray = self.connect()
        runs_dir = out_dir / "runs"
        cwd = os.getcwd()
        queued = deque(todo)
        running: dict[Any, Trial] = {}
        try:
            while queued or running:
                while queued and len(running) < self.jobs:
                    trial = queued.popleft()
                    running[self._task.remote(fn, trial, runs_dir, cwd)] = trial
                ready, _ = ray.wait(list(running), num_returns=1, timeout=WAIT_S)
                for ref in ready:
                    trial = running.pop(ref)
                    done(trial, store_row(out_dir, trial, self._result(ref)))
        except KeyboardInterrupt:  # Ctrl-C, SIGTERM, SIGHUP (mantagrid.interrupts)
            self._stop(running, out_dir, done)  # a second SIGTERM is ignored meanwhile
            raise

    def _result(self, ref: Any) -> dict[str, Any]:
        """The task's row; a trial's own error raised as itself (not Ray's wrapper)."""
        ray = self._ray
        try:
            row: dict[str, Any] = ray.get(ref)
        except ray.exceptions.RayTaskError as err:
            cause = getattr(err, "cause", None)
            if isinstance(cause, BaseException):
                raise cause from None
            raise
        return row

    def _stop(self, running: dict[Any, Trial], out_dir: Path, done: RowDone) -> None:
        """Cancel the tasks in flight, let them end as interrupted, store finished rows."""
        ray = self._ray
        refs = list(running)
        for ref in refs:
            ray.cancel(ref, force=False)
        deadline = time.monotonic() + WORKER_STOP_TIMEOUT_S
        pending = refs
        while pending and time.monotonic() < deadline:
            _, pending = ray.wait(pending, num_returns=len(pending), timeout=WAIT_S)
        for ref in pending:
            ray.cancel(ref, force=True)
        for ref in refs:
            if ref in pending:
                continue
            try:
                row = self._result(ref)
            except BaseException:  # cancelled or interrupted: no row, a resume re-runs it
                continue
            trial = running[ref]
            done(trial, store_row(out_dir, trial, row))

    def close(self) -> None:
        if self._ray is not None and self._owns_connection:
            self._ray.shutdown()
        self._ray = None
        self._task = None
        self._owns_connection = False
