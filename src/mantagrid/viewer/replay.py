"""``mantagrid replay RUN_DIR``: serve a run folder's replay page (``viewer/replay_page.py``).

:func:`serve_replay` starts a viser server bound to ``host`` (127.0.0.1 unless told
otherwise), puts the page of one :class:`~mantagrid.viewer.replay_frames.Replay` on it and
advances a playing replay :data:`TICK_S` after :data:`TICK_S` until stopped. Needs the
``view`` extra (viser); :func:`require_viser` says how to install it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

from mantagrid.errors import MissingExtraError
from mantagrid.viewer.replay_frames import Replay

TICK_S = 1.0 / 30.0
"""How often a playing replay advances (wall seconds)."""


def require_viser() -> Any:
    """The ``viser`` module, or :class:`MissingExtraError` naming the extra."""
    try:
        import viser
    except ImportError:
        raise MissingExtraError(
            "the browser viewer needs viser: pip install 'mantagrid[view]'"
        ) from None
    return viser


def serve_replay(
    replay: Replay,
    *,
    host: str = "127.0.0.1",
    port: int = 8080,
    at_s: float = 0.0,
    on_ready: Callable[[str], None] | None = None,
    stop: threading.Event | None = None,
) -> None:
    """Serve ``replay`` until ``stop`` is set (or Ctrl-C / SIGTERM end the process)."""
    viser = require_viser()
    from mantagrid.viewer.replay_page import ReplayPage

    server = viser.ViserServer(host=host, port=port, verbose=False)
    try:
        page = ReplayPage(server, replay, at_s=at_s)
        if on_ready is not None:
            on_ready(f"http://{host}:{server.get_port()}")
        stop = stop or threading.Event()
        last = time.monotonic()
        while not stop.wait(TICK_S):
            now = time.monotonic()
            page.tick(now - last)
            last = now
    finally:
        server.stop()
