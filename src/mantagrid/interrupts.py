"""Stopping on a signal the way Ctrl-C stops: SIGTERM and SIGHUP as ``KeyboardInterrupt``.

Schedulers, ``timeout``, containers and cluster engines stop a process with SIGTERM (and a
closed terminal sends SIGHUP). Python's default for both is to die at once: run folders
stay ``"running"``, the last buffered trajectory part is lost, hardware actuators keep the
last command. Inside :func:`stop_on_signals` those signals raise :class:`Interrupted`, a
``KeyboardInterrupt`` that carries the signal number, in the main thread, so that every
``with`` block and every handler written for Ctrl-C runs for them too:

- a :class:`~mantagrid.recording.RunFolder` flushes its trajectory and closes with status
  ``"interrupted: SIGTERM"`` (``"interrupted: SIGINT"`` for Ctrl-C);
- the hardware platform brings every actuator to a safe stop;
- the ``mantagrid`` command exits with status 128 + the signal number (130 for SIGINT,
  143 for SIGTERM, 129 for SIGHUP), the shell's convention for a process a signal ended.

Only the first signal raises: one that arrives while the program is cleaning up after it
is counted and otherwise ignored, so the cleanup finishes (SIGKILL still ends everything).
Nothing is installed at import.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from types import FrameType

STOP_SIGNALS: tuple[signal.Signals, ...] = tuple(
    getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name)
)
"""The signals :func:`stop_on_signals` turns into :class:`Interrupted` by default."""


class Interrupted(KeyboardInterrupt):
    """A stop requested by a signal (``signum``); handled wherever Ctrl-C is."""

    def __init__(self, signum: int) -> None:
        self.signum = int(signum)
        super().__init__(f"stopped by {signal_name(self.signum)}")


def signal_name(signum: int) -> str:
    """``SIGTERM`` for 15, and so on; ``signal N`` for a number without a name."""
    try:
        return signal.Signals(signum).name
    except ValueError:
        return f"signal {signum}"


def signal_of(exc: BaseException) -> int:
    """The signal behind an interruption: its ``signum``, SIGINT for a plain Ctrl-C."""
    return exc.signum if isinstance(exc, Interrupted) else int(signal.SIGINT)


def exit_status(exc: BaseException) -> int:
    """The exit status of a process ended by ``exc``: 128 + the signal number."""
    return 128 + signal_of(exc)


def interrupted_status(exc: BaseException) -> str:
    """The run-folder status of a run ended by ``exc``: ``"interrupted: SIGTERM"``."""
    return f"interrupted: {signal_name(signal_of(exc))}"


class _State:
    """The signal that stopped the program (the first one) and how many came after it."""

    def __init__(self) -> None:
        self.first: int | None = None
        self.ignored = 0


_state = _State()


def received_signal() -> int | None:
    """The signal a :func:`stop_on_signals` block was stopped by, if any (the latest block)."""
    return _state.first


@contextmanager
def stop_on_signals(signals: Sequence[int] = STOP_SIGNALS) -> Iterator[None]:
    """Within the block, ``signals`` raise :class:`Interrupted` in the main thread.

    The previous handlers come back when the block ends. Outside the main thread (where
    Python cannot install handlers) the block runs unchanged.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    _state.first = None
    _state.ignored = 0

    def handler(signum: int, frame: FrameType | None) -> None:
        if _state.first is not None:
            _state.ignored += 1  # already stopping: let the cleanup finish
            return
        _state.first = signum
        raise Interrupted(signum)

    previous = {sig: signal.signal(sig, handler) for sig in signals}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)
