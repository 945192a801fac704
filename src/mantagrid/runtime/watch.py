"""Recorders attached from outside a job, for the episodes run inside a ``with`` block.

A job that builds its own platforms and recorders deep inside (an experiment's trial) can
still be watched: ``with watching(factory):`` makes every :func:`run_episode
<mantagrid.runtime.loop.run_episode>` in the block ask ``factory(platform)`` for one more
recorder (``None``: none). ``mantagrid experiment NAME --trial KEY --view`` uses it to show
one trial in the browser without the trial's code knowing. The factory is held in a context
variable, so it applies to this thread's (or task's) episodes only and is gone after the
block.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from contextvars import ContextVar

from mantagrid.platform.base import Platform
from mantagrid.recording.recorder import Recorder

WatchFactory = Callable[[Platform], Recorder | None]
"""Given the platform an episode runs on: the recorder to add to it, or ``None``."""

_FACTORY: ContextVar[WatchFactory | None] = ContextVar("mantagrid_watch", default=None)


@contextlib.contextmanager
def watching(factory: WatchFactory) -> Iterator[None]:
    """Add ``factory(platform)``'s recorder to every episode run inside the block."""
    token = _FACTORY.set(factory)
    try:
        yield
    finally:
        _FACTORY.reset(token)


def watchers(platform: Platform) -> list[Recorder]:
    """The recorders the enclosing :func:`watching` adds for an episode on ``platform``."""
    factory = _FACTORY.get()
    if factory is None:
        return []
    recorder = factory(platform)
    return [] if recorder is None else [recorder]
