"""MuJoCo's warnings, routed to Python's logging: each kind once, the repeats counted.

MuJoCo prints its warnings itself (and appends them to ``MUJOCO_LOG.TXT`` in the working
folder): a draped sheet's first steps, for instance, print the same "Flex stiffness is too
ill-conditioned" paragraph several times before a run has begun. The MuJoCo backends
install :func:`route_mujoco_warnings` when they are created, unless the process already has
a handler of its own (MuJoCo's ``set_mju_user_warning``). The first warning of each kind (its
text with the numbers taken out) goes to the ``mantagrid.mujoco`` logger; the repeats are
counted (:func:`warning_counts`). The backends still report the solver's warnings as events
from MuJoCo's own counters (``solver_warning``), so nothing a run needs is lost.
"""

from __future__ import annotations

import logging
import re
import threading
from collections import Counter

import mujoco

log = logging.getLogger("mantagrid.mujoco")
_NUMBER = re.compile(r"[-+]?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?")
_counts: Counter[str] = Counter()
_lock = threading.Lock()


def warning_kind(message: str) -> str:
    """The warning's text with its numbers (a DOF, a time, a residual) replaced by ``#``."""
    return _NUMBER.sub("#", " ".join(message.split()))


def _handle(message: str) -> None:
    kind = warning_kind(message)
    with _lock:
        _counts[kind] += 1
        first = _counts[kind] == 1
    if first:
        log.warning("MuJoCo: %s (repeats of this warning are counted, not printed)", message)


def route_mujoco_warnings() -> bool:
    """Install the handler unless one is installed already; whether ours is in place."""
    current = mujoco.get_mju_user_warning()
    if current is None:
        mujoco.set_mju_user_warning(_handle)
        return True
    return current is _handle


def warning_counts() -> dict[str, int]:
    """How many MuJoCo warnings of each kind this process had, since the handler went in."""
    with _lock:
        return dict(_counts)
