"""Figures of a finished run, drawn as a courtesy: a failure is a warning, not a failed run.

By the time a job draws its figures, its trajectory, events and summary are on disk. A
figure that cannot be written (a full disk, a read-only folder, a plotting error) must not
turn that run into a failure or hide its report, so :func:`draw_figures` logs one warning
line and returns what went wrong, for the job to note in its summary.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from pathlib import Path

from mantagrid.recording.plain import one_line

log = logging.getLogger(__name__)


def draw_figures(draw: Callable[[], object], run_dir: Path) -> str | None:
    """Call ``draw``; on an error, warn and return ``"failed: <why>"`` (``None`` if drawn)."""
    try:
        draw()
    except Exception as err:
        why = one_line(str(err)) or type(err).__name__
        log.warning("warning: the figures of %s were not drawn: %s", run_dir, why)
        return f"failed: {why}"
    return None
