"""``mantagrid replay RUN_DIR``: serve a run folder's replay page (``viewer/replay_page.py``).

:func:`serve_replay` starts a viser server bound to ``host`` (127.0.0.1 unless told
otherwise), puts the page of one :class:`~mantagrid.viewer.replay_frames.Replay` on it and
advances a playing replay :data:`TICK_S` after :data:`TICK_S` until stopped. Needs the
``view`` extra (viser); without it :func:`~mantagrid.viewer.server.start_server` says how
to install it.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable

from mantagrid.viewer.replay_frames import Replay
from mantagrid.viewer.server import DEFAULT_HOST, DEFAULT_PORT, start_server, url_of

TICK_S = 1.0 / 30.0
"""How often a playing replay advances (wall seconds)."""


def serve_replay(
    replay: Replay,
    *,
    host: str = DEFAULT_HOST,
    port: int = DEFAULT_PORT,
    at_s: float = 0.0,
    on_ready: Callable[[str], None] | None = None,
    stop: threading.Event | None = None,
) -> None:
    """Serve ``replay`` until ``stop`` is set (or Ctrl-C / SIGTERM end the process)."""
    server = start_server(host, port)  # one line naming the view extra without viser
    from mantagrid.viewer.replay_page import ReplayPage

    try:
        page = ReplayPage(server, replay, at_s=at_s)
        if on_ready is not None:
            on_ready(url_of(server))
        stop = stop or threading.Event()
        last = time.monotonic()
        while not stop.wait(TICK_S):
            now = time.monotonic()
            page.tick(now - last)
            last = now
    finally:
        server.stop()
